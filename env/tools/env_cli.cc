#include "env/tools/env_cli.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "common/flags.h"
#include "common/seed.h"
#include "env/car_racing_env.h"
#include "env/env_wrappers.h"
#include "env/image/image.h"
#include "env/image/video_writer.h"
#include "env/render/canvas.h"
#include "env/track_io.h"

namespace xgdrl::env {
namespace {

// Uniform over the action box, like Gymnasium's action_space.sample().
class RandomActions {
 public:
  explicit RandomActions(uint64_t seed) : rng_(seed) {}
  Action Next() {
    std::uniform_real_distribution<float> steer(-1, 1), unit(0, 1);
    Action a;
    a.steer = steer(rng_);
    a.gas = unit(rng_);
    a.brake = unit(rng_);
    return a;
  }

 private:
  std::mt19937_64 rng_;
};

std::string FramePath(const std::string& dir, int episode, int step) {
  char name[64];
  std::snprintf(name, sizeof(name), "ep%03d_step%04d.png", episode, step);
  return (std::filesystem::path(dir) / name).string();
}

Status ValidateRollout(const RolloutOptions& o) {
  if (o.episodes < 1) return InvalidArgumentError("--episodes must be >= 1");
  if (o.max_steps < 1) return InvalidArgumentError("--max-steps must be >= 1");
  if (!o.render && !o.frames_dir.empty()) {
    return InvalidArgumentError(
        "--frames needs the state image; drop --no-render");
  }
  if (!o.random_policy) XG_RETURN_IF_ERROR(ValidateAction(o.action));
  return Status::Ok();
}

}  // namespace

StatusOr<std::vector<EpisodeSummary>> RunRollout(const RolloutOptions& o,
                                                 std::ostream& out) {
  XG_RETURN_IF_ERROR(ValidateRollout(o));
  std::shared_ptr<const Track> file_track;
  if (!o.track_file.empty()) {
    XG_ASSIGN_OR_RETURN(Track t, ReadTrackJson(o.track_file));
    file_track = std::make_shared<const Track>(std::move(t));
  }
  EnvOptions env_options;
  env_options.render = o.render;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<CarRacingEnv> env,
                      CarRacingEnv::Create(env_options));

  std::ofstream csv;
  if (!o.csv_file.empty()) {
    csv.open(o.csv_file);
    if (!csv) return UnavailableError("cannot write CSV file " + o.csv_file);
    csv << "episode,step,x,y,angle,speed,reward,return,tiles_visited,"
           "tiles_total,terminated,truncated,lap_finished\n";
    csv.precision(9);
  }
  if (!o.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.frames_dir, ec);
    if (ec) {
      return UnavailableError("cannot create frames directory " + o.frames_dir +
                              ": " + ec.message());
    }
  }
  std::unique_ptr<VideoWriter> video;
  if (!o.video_file.empty()) {
    XG_ASSIGN_OR_RETURN(video, VideoWriter::Open(o.video_file, kHumanWidth,
                                                 kHumanHeight, kFps));
  }
  std::vector<uint8_t> human;
  auto record = [&](int episode, int step) -> Status {
    if (!o.frames_dir.empty()) {
      XG_RETURN_IF_ERROR(WritePng(FramePath(o.frames_dir, episode, step),
                                  env->observation(), kStateWidth,
                                  kStateHeight));
    }
    if (video != nullptr) {
      XG_RETURN_IF_ERROR(env->RenderHuman(&human));
      XG_RETURN_IF_ERROR(video->Write(human));
    }
    return Status::Ok();
  };

  std::vector<EpisodeSummary> summaries;
  for (int e = 0; e < o.episodes; ++e) {
    EpisodeSummary sum;
    if (file_track != nullptr) {
      env->Reset(file_track);
      sum.seed = file_track->seed.value_or(0);
    } else {
      sum.seed = o.seed + static_cast<uint64_t>(e);
      XG_RETURN_IF_ERROR(env->Reset(sum.seed));
    }
    if (e == 0 && !o.save_track_file.empty()) {
      XG_RETURN_IF_ERROR(WriteTrackJson(env->sim().track(), o.save_track_file));
    }
    XG_RETURN_IF_ERROR(record(e, 0));
    RandomActions policy(DeriveSeed(o.seed, {static_cast<uint64_t>(e)}));
    const CarRacingSim& sim = env->sim();
    StepResult r;
    while (!r.done() && sim.steps() < o.max_steps) {
      const Action a = o.random_policy ? policy.Next() : o.action;
      XG_ASSIGN_OR_RETURN(r, env->Step(a));
      if (csv.is_open()) {
        csv << e << ',' << sim.steps() << ',' << sim.hull_x() << ','
            << sim.hull_y() << ',' << sim.hull_angle() << ',' << sim.speed()
            << ',' << r.reward << ',' << sim.total_reward() << ','
            << sim.tiles_visited() << ',' << sim.tiles_total() << ','
            << r.terminated << ',' << r.truncated << ',' << r.lap_finished
            << '\n';
      }
      XG_RETURN_IF_ERROR(record(e, sim.steps()));
    }
    sum.steps = sim.steps();
    sum.episode_return = sim.total_reward();
    sum.tiles_visited = sim.tiles_visited();
    sum.tiles_total = sim.tiles_total();
    sum.terminated = r.terminated;
    sum.truncated = r.truncated;
    sum.lap_finished = r.lap_finished;
    char line[256];
    std::snprintf(line, sizeof(line),
                  "episode %d seed %llu: return %.2f steps %d tiles %d/%d%s\n",
                  e, static_cast<unsigned long long>(sum.seed),
                  sum.episode_return, sum.steps, sum.tiles_visited,
                  sum.tiles_total,
                  sum.lap_finished ? " (lap finished)"
                  : sum.terminated ? " (off the playfield)"
                  : sum.truncated  ? " (time limit)"
                                   : " (max steps)");
    out << line;
    summaries.push_back(sum);
  }
  if (csv.is_open()) {
    csv.close();
    if (!csv) return UnavailableError("failed writing CSV file " + o.csv_file);
  }
  if (video != nullptr) XG_RETURN_IF_ERROR(video->Close());
  return summaries;
}

namespace {

using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// CPU seconds of this process (all threads, e.g. the GL rasteriser's).
double ProcessCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Per-run rates, per wall second and per CPU second. On a shared machine
// the CPU-second figure is what one uncontended core would do.
struct Rates {
  std::vector<double> wall, cpu;              // env steps
  std::vector<double> calls_wall, calls_cpu;  // step() calls
};

// One timed run: `step` returns (env steps taken, episode ended).
template <typename StepFn, typename ResetFn>
Status TimeRun(double seconds, StepFn step, ResetFn reset, Rates* rates) {
  int64_t env_steps = 0, calls = 0;
  const double cpu_start = ProcessCpuSeconds();
  const Clock::time_point start = Clock::now();
  const Clock::time_point end =
      start + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(seconds));
  Clock::time_point now = start;
  while (now < end) {
    XG_ASSIGN_OR_RETURN(auto r, step());
    env_steps += r.first;
    calls += 1;
    if (r.second) XG_RETURN_IF_ERROR(reset());
    now = Clock::now();
  }
  const double wall = std::chrono::duration<double>(now - start).count();
  const double cpu = std::max(ProcessCpuSeconds() - cpu_start, 1e-9);
  rates->wall.push_back(env_steps / wall);
  rates->cpu.push_back(env_steps / cpu);
  rates->calls_wall.push_back(calls / wall);
  rates->calls_cpu.push_back(calls / cpu);
  return Status::Ok();
}

void PrintRate(std::ostream& out, const std::string& what, double wall,
               double cpu) {
  char line[200];
  std::snprintf(line, sizeof(line),
                "%-45s %9.0f steps/s  (%6.1f us/step; %9.0f per CPU-s)\n",
                what.c_str(), wall, 1e6 / wall, cpu);
  out << line;
}

}  // namespace

Status RunBench(const BenchOptions& o, std::ostream& out) {
  if (o.seconds <= 0) return InvalidArgumentError("--seconds must be > 0");
  if (o.repeats < 1) return InvalidArgumentError("--repeats must be >= 1");
  if (o.frame_skip < 1) {
    return InvalidArgumentError("--frame-skip must be >= 1");
  }
  const double run_seconds = o.seconds / o.repeats;
  char head[160];
  std::snprintf(head, sizeof(head),
                "median of %d runs of %.2f s each, random actions, resets "
                "included\n",
                o.repeats, run_seconds);
  out << head;

  // Physics only: the simulator alone.
  {
    CarRacingSim sim;
    uint64_t episode = 0;
    XG_RETURN_IF_ERROR(sim.Reset(o.seed));
    RandomActions policy(DeriveSeed(o.seed, {1}));
    Rates rates;
    for (int i = 0; i < o.repeats; ++i) {
      XG_RETURN_IF_ERROR(TimeRun(
          run_seconds,
          [&]() -> StatusOr<std::pair<int, bool>> {
            XG_ASSIGN_OR_RETURN(StepResult r, sim.Step(policy.Next()));
            return std::make_pair(1, r.done());
          },
          [&] { return sim.Reset(o.seed + ++episode); }, &rates));
    }
    PrintRate(out, "physics only:", Median(rates.wall), Median(rates.cpu));
  }

  // Restore of a 500-step snapshot into a sim one step past it: the cost
  // an explainer pays per Monte-Carlo rollout (rebuild + replay).
  {
    CarRacingSim sim;
    XG_RETURN_IF_ERROR(sim.Reset(o.seed));
    RandomActions policy(DeriveSeed(o.seed, {4}));
    while (sim.steps() < 500) {
      XG_ASSIGN_OR_RETURN(StepResult r, sim.Step(policy.Next()));
      if (r.done()) return InternalError("bench episode ended before step 500");
    }
    const SimSnapshot snap = sim.Snapshot();
    Rates rates;
    for (int i = 0; i < o.repeats; ++i) {
      XG_RETURN_IF_ERROR(TimeRun(
          run_seconds,
          [&]() -> StatusOr<std::pair<int, bool>> {
            XG_RETURN_IF_ERROR(sim.Step(policy.Next()).status());
            XG_RETURN_IF_ERROR(sim.Restore(snap));
            return std::make_pair(1, false);
          },
          [] { return Status::Ok(); }, &rates));
    }
    char line[200];
    std::snprintf(line, sizeof(line),
                  "%-45s %9.2f ms/restore (%.2f ms per CPU)\n",
                  "restore of a 500-step snapshot:", 1e3 / Median(rates.wall),
                  1e3 / Median(rates.cpu));
    out << line;
  }

  for (const std::string& backend : o.backends) {
    EnvOptions env_options;
    env_options.frame_stack_depth = 3;  // the paper's state, as measured before
    env_options.render_options.state_backend = backend;
    XG_ASSIGN_OR_RETURN(std::unique_ptr<CarRacingEnv> env,
                        CarRacingEnv::Create(env_options));
    const std::string tag = " [" + backend + "]";
    // Physics + the 96x96 state image every step.
    {
      uint64_t episode = 0;
      XG_RETURN_IF_ERROR(env->Reset(o.seed));
      RandomActions policy(DeriveSeed(o.seed, {2}));
      Rates rates;
      for (int i = 0; i < o.repeats; ++i) {
        XG_RETURN_IF_ERROR(TimeRun(
            run_seconds,
            [&]() -> StatusOr<std::pair<int, bool>> {
              XG_ASSIGN_OR_RETURN(StepResult r, env->Step(policy.Next()));
              return std::make_pair(1, r.done());
            },
            [&] { return env->Reset(o.seed + ++episode); }, &rates));
      }
      PrintRate(out, "physics + state image every step" + tag + ":",
                Median(rates.wall), Median(rates.cpu));
    }
    // Frame skip: repeat each action, render the last step only.
    {
      uint64_t episode = 0;
      XG_RETURN_IF_ERROR(env->Reset(o.seed));
      FrameSkipEnv skip(env.get(), o.frame_skip);
      RandomActions policy(DeriveSeed(o.seed, {3}));
      Rates rates;
      for (int i = 0; i < o.repeats; ++i) {
        XG_RETURN_IF_ERROR(TimeRun(
            run_seconds,
            [&]() -> StatusOr<std::pair<int, bool>> {
              XG_ASSIGN_OR_RETURN(SkipStepResult r, skip.Step(policy.Next()));
              return std::make_pair(r.env_steps, r.done());
            },
            [&] { return env->Reset(o.seed + ++episode); }, &rates));
      }
      const std::string k = std::to_string(o.frame_skip);
      PrintRate(out, "frame skip " + k + " (env steps)" + tag + ":",
                Median(rates.wall), Median(rates.cpu));
      PrintRate(out, "frame skip " + k + " (agent steps)" + tag + ":",
                Median(rates.calls_wall), Median(rates.calls_cpu));
    }
  }
  return Status::Ok();
}

namespace {

constexpr char kTopUsage[] =
    "usage: xgdrl-env <command> [flags]\n"
    "CarRacing-v3 simulator tool.\n\n"
    "commands:\n"
    "  rollout   run episodes with a constant or random policy; CSV, PNG "
    "frames, MP4\n"
    "  bench     steps/s: physics only, rendered, and with frame skip\n\n"
    "Run 'xgdrl-env <command> --help' for its flags.\n";

int Fail(std::ostream& err, const Status& s, int code) {
  err << "xgdrl-env: " << s.ToString() << "\n";
  return code;
}

int RolloutMain(int argc, char** argv, std::ostream& out, std::ostream& err) {
  FlagSet flags("xgdrl-env rollout",
                "Runs CarRacing-v3 episodes and prints each episode's return. "
                "Episode e plays the track of seed S+e (or --track).");
  int64_t seed = 0, episodes = 1, max_steps = kMaxEpisodeSteps;
  std::string action, policy, track, save_track, csv, frames, video;
  bool no_render = false;
  flags.AddInt("seed", &seed, "track seed of the first episode (>= 0)");
  flags.AddInt("episodes", &episodes, "number of episodes");
  flags.AddInt("max-steps", &max_steps, "step cap per episode");
  flags.AddString("action", &action, "constant action STEER,GAS,BRAKE");
  flags.AddString("policy", &policy, "'random': uniform over the action box");
  flags.AddString("track", &track, "JSON track file to play (env/track_io.h)");
  flags.AddString("save-track", &save_track,
                  "write the first episode's track as JSON");
  flags.AddString("csv", &csv, "per-step CSV file");
  flags.AddString("frames", &frames, "directory for 96x96 state PNGs");
  flags.AddString("video", &video, "MP4 of the 600x400 human view");
  flags.AddBool("no-render", &no_render, "skip the state image (physics only)");
  Status s = flags.Parse(argc, argv, 2);
  if (!s.ok()) return Fail(err, s, 2);
  if (flags.help_requested()) {
    out << flags.Usage();
    return 0;
  }
  if (!flags.positional().empty()) {
    return Fail(err,
                InvalidArgumentError("unexpected argument '" +
                                     flags.positional()[0] + "'"),
                2);
  }
  RolloutOptions o;
  if (seed < 0)
    return Fail(err, InvalidArgumentError("--seed must be >= 0"), 2);
  o.seed = static_cast<uint64_t>(seed);
  o.episodes = static_cast<int>(std::min<int64_t>(episodes, 1 << 30));
  o.max_steps = static_cast<int>(std::min<int64_t>(max_steps, 1 << 30));
  if (action.empty() == policy.empty()) {
    return Fail(
        err,
        InvalidArgumentError("give exactly one of --action STEER,GAS,BRAKE or "
                             "--policy random"),
        2);
  }
  if (!policy.empty()) {
    if (policy != "random") {
      return Fail(err,
                  InvalidArgumentError("unknown --policy '" + policy +
                                       "' (only 'random')"),
                  2);
    }
    o.random_policy = true;
  } else {
    StatusOr<Action> a = ParseAction(action);
    if (!a.ok()) return Fail(err, a.status(), 2);
    o.action = *a;
  }
  o.track_file = track;
  o.save_track_file = save_track;
  o.csv_file = csv;
  o.frames_dir = frames;
  o.video_file = video;
  o.render = !no_render;
  StatusOr<std::vector<EpisodeSummary>> r = RunRollout(o, out);
  if (!r.ok()) {
    return Fail(err, r.status(),
                r.status().code() == StatusCode::kInvalidArgument ? 2 : 1);
  }
  return 0;
}

int BenchMain(int argc, char** argv, std::ostream& out, std::ostream& err) {
  FlagSet flags("xgdrl-env bench",
                "Prints median steps/s for physics only, physics + state "
                "image every step, and frame skip. Pin it: taskset -c 0.");
  BenchOptions o;
  int64_t repeats = o.repeats, frame_skip = o.frame_skip, seed = 0;
  flags.AddDouble("seconds", &o.seconds, "seconds per mode");
  flags.AddInt("repeats", &repeats, "runs per mode (the median is printed)");
  flags.AddInt("frame-skip", &frame_skip, "action repeat of the third mode");
  flags.AddInt("seed", &seed, "first track seed (>= 0)");
  std::string backends = "osmesa,cpu";
  flags.AddString("backends", &backends,
                  "state canvas backends to time, comma-separated");
  Status s = flags.Parse(argc, argv, 2);
  if (!s.ok()) return Fail(err, s, 2);
  if (flags.help_requested()) {
    out << flags.Usage();
    return 0;
  }
  if (!flags.positional().empty() || seed < 0) {
    return Fail(err, InvalidArgumentError("bad arguments (see --help)"), 2);
  }
  o.repeats = static_cast<int>(std::min<int64_t>(repeats, 1000));
  o.frame_skip = static_cast<int>(std::min<int64_t>(frame_skip, 1000));
  o.seed = static_cast<uint64_t>(seed);
  o.backends.clear();
  std::stringstream list(backends);
  for (std::string name; std::getline(list, name, ',');) {
    if (!IsCanvasBackend(name)) {
      return Fail(
          err,
          InvalidArgumentError("--backends: unknown backend '" + name +
                               "' (known: " + KnownCanvasBackends() + ")"),
          2);
    }
    o.backends.push_back(name);
  }
  s = RunBench(o, out);
  if (!s.ok()) {
    return Fail(err, s, s.code() == StatusCode::kInvalidArgument ? 2 : 1);
  }
  return 0;
}

}  // namespace

int EnvCliMain(int argc, char** argv, std::ostream& out, std::ostream& err) {
  if (argc < 2) {
    err << kTopUsage;
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    out << kTopUsage;
    return 0;
  }
  if (command == "rollout") return RolloutMain(argc, argv, out, err);
  if (command == "bench") return BenchMain(argc, argv, out, err);
  err << "xgdrl-env: unknown command '" << command << "'\n\n" << kTopUsage;
  return 2;
}

}  // namespace xgdrl::env
