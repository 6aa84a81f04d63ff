// The "cpu" state backend against "osmesa" on real driving: the same
// episodes stepped in two envs that differ only in the state canvas.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "env/car_racing_env.h"
#include "tests/env/pure_pursuit.h"

namespace xgdrl::env {
namespace {

std::unique_ptr<CarRacingEnv> MakeEnv(const std::string& backend) {
  EnvOptions options;
  options.frame_stack_depth = 4;
  options.render_options.state_backend = backend;
  StatusOr<std::unique_ptr<CarRacingEnv>> env = CarRacingEnv::Create(options);
  XG_CHECK(env.ok()) << env.status();
  return std::move(env).value();
}

double MeanAbsDiff(const std::vector<uint8_t>& a,
                   const std::vector<uint8_t>& b) {
  XG_CHECK(a.size() == b.size() && !a.empty());
  long sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(a[i] - b[i]);
  return static_cast<double>(sum) / a.size();
}

// 1,000 states from 10 tracks: a pure-pursuit driver (with a wobble, so the
// car also turns, brakes and leaves the road), every 4th step rendered,
// the zoom-in of the first second included.
TEST(StateBackendParityTest, CpuMatchesOsmesaWithin1On1000StatesOf10Tracks) {
  constexpr int kTracks = 10, kStatesPerTrack = 100, kStepsPerState = 4;
  auto gl = MakeEnv("osmesa"), cpu = MakeEnv("cpu");
  double sum = 0, worst = 0;
  int states = 0, identical = 0;
  for (int track = 0; track < kTracks; ++track) {
    const uint64_t seed = 500 + track;  // neither eval nor validation seeds
    ASSERT_TRUE(gl->Reset(seed).ok());
    ASSERT_TRUE(cpu->Reset(seed).ok());
    PurePursuit driver(gl->sim().track(), 70 + 5 * track);
    for (int state = 0; state < kStatesPerTrack; ++state) {
      for (int k = 0; k < kStepsPerState; ++k) {
        const CarRacingSim& sim = gl->sim();
        Action a = driver.Act(sim.hull_x(), sim.hull_y(), sim.hull_angle(),
                              sim.speed());
        const int i = state * kStepsPerState + k;
        if ((i / 60) % 3 == 2) a.steer = i % 120 < 60 ? 1.0f : -1.0f;
        const bool render = k + 1 == kStepsPerState;
        auto rg = gl->Step(a, render);
        auto rc = cpu->Step(a, render);
        ASSERT_TRUE(rg.ok() && rc.ok());
        ASSERT_EQ(rg->reward, rc->reward);  // the physics is shared
      }
      const double d = MeanAbsDiff(gl->observation(), cpu->observation());
      sum += d;
      worst = std::max(worst, d);
      identical += gl->observation() == cpu->observation();
      ++states;
    }
  }
  const double mean = sum / states;
  RecordProperty("mean_abs_diff", std::to_string(mean));
  EXPECT_EQ(states, kTracks * kStatesPerTrack);
  EXPECT_LE(mean, 1.0) << "worst state " << worst;
  EXPECT_LE(worst, 3.0);
  std::printf(
      "cpu vs osmesa: mean abs diff %.4f/255 over %d states (worst "
      "%.4f, %d identical)\n",
      mean, states, worst, identical);
}

bool OsmesaMapped() {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    if (line.find("libOSMesa") != std::string::npos) return true;
  }
  return false;
}

// An env on the cpu backend (the actors' default) never loads libOSMesa,
// and with it Mesa and LLVM; the first human view does. Checked in a fresh
// process (threadsafe death tests re-execute the binary), since other tests
// here load it.
TEST(StateBackendTest, CpuStatesNeverLoadOsmesaUntilAHumanView) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        auto env = MakeEnv("cpu");
        XG_CHECK(env->Reset(3).ok());
        for (int i = 0; i < 20; ++i) XG_CHECK(env->Step({0, 0.5f, 0}).ok());
        if (OsmesaMapped()) std::_Exit(1);
        std::vector<uint8_t> rgb;
        XG_CHECK(env->RenderHuman(&rgb).ok());
        std::_Exit(OsmesaMapped() ? 0 : 2);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace xgdrl::env
