// xgdrl-render-bench: median microseconds per frame of the state (96x96) and
// human (600x400) views over a scripted scene: the car drives along a loop
// road (zoom-in during the first 50 frames, then full zoom), with changing
// indicator values and score.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

#include "common/flags.h"
#include "common/tool_main.h"
#include "env/render/renderer.h"
#include "env/render/synthetic_scene.h"

namespace {

using xgdrl::env::Scene;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

Scene ScriptedScene(const xgdrl::env::SyntheticRoad& road, int frame) {
  const int n = static_cast<int>(road.centre.size());
  const float steer = 0.4f * std::sin(frame * 0.05f);
  Scene scene = xgdrl::env::MakeCarScene(
      &road.quads, road.centre[(frame / 4) % n], 0.02 * (frame + 1), steer);
  scene.hull_velocity = {0, 20.0f + 10.0f * std::sin(frame * 0.01f)};
  scene.hull_angular_velocity = 0.5f * std::cos(frame * 0.07f);
  for (auto& w : scene.wheels) {
    w.omega = 40.0f;
    w.phase = 0.3f * frame;
  }
  scene.total_reward = 0.7 * frame - 10;
  return scene;
}

xgdrl::Status RunBench(int argc, char** argv) {
  xgdrl::FlagSet flags("xgdrl-render-bench",
                       "Prints median us/frame of the state and human views.");
  std::string backend = "osmesa", human_backend = "osmesa";
  int64_t frames = 2000, human_frames = 200, supersample = 2;
  bool no_offset = false;
  flags.AddString("backend", &backend, "state canvas backend (osmesa, cpu)");
  flags.AddString("human_backend", &human_backend, "600x400 canvas backend");
  flags.AddInt("frames", &frames, "state frames to time");
  flags.AddInt("human_frames", &human_frames, "human frames to time");
  flags.AddInt("state_supersample", &supersample,
               "samples per state pixel along each axis");
  flags.AddBool("no_offset", &no_offset, "skip the smoothscale offset table");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return xgdrl::Status::Ok();
  }
  xgdrl::env::RenderOptions options;
  options.state_backend = backend;
  options.human_backend = human_backend;
  options.state_supersample = static_cast<int>(supersample);
  options.smoothscale_offset = !no_offset;
  XG_ASSIGN_OR_RETURN(auto renderer,
                      xgdrl::env::SceneRenderer::Create(options));
  const auto road = xgdrl::env::MakeLoopRoad(150.0, 30);
  std::vector<uint8_t> state(xgdrl::env::kStateBytes);
  std::vector<uint8_t> human(xgdrl::env::kHumanBytes);
  auto time_view = [&](int64_t n, bool human_view) {
    std::vector<double> us;
    for (int64_t f = 0; f < n; ++f) {
      const Scene scene = ScriptedScene(road, static_cast<int>(f));
      const auto t0 = std::chrono::steady_clock::now();
      if (human_view) {
        const xgdrl::Status s = renderer->RenderHuman(scene, human.data());
        XG_CHECK(s.ok()) << s;
      } else {
        renderer->RenderState(scene, state.data());
      }
      const auto t1 = std::chrono::steady_clock::now();
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    return us;
  };
  const std::vector<double> state_us = time_view(frames, false);
  const std::vector<double> human_us = time_view(human_frames, true);
  // Full zoom only (frames >= 50) for the steady-state figure.
  const std::vector<double> steady(
      state_us.begin() + std::min<int64_t>(50, state_us.size()),
      state_us.end());
  std::printf("backend %s, state supersample %d, %d road quads\n",
              backend.c_str(), options.state_supersample,
              static_cast<int>(road.quads.size()));
  std::printf(
      "state 96x96:   median %.1f us/frame (full zoom %.1f), %lld frames\n",
      Median(state_us), Median(steady), static_cast<long long>(frames));
  std::printf("human 600x400: median %.1f us/frame, %lld frames\n",
              Median(human_us), static_cast<long long>(human_frames));
  return xgdrl::Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-render-bench",
                            [&] { return RunBench(argc, argv); });
}
