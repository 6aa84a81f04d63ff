#include "eval/eval_output.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace xgdrl::eval {
namespace {

std::string Num(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

std::string Opt(const std::optional<double>& v) {
  return v.has_value() ? Num(*v) : std::string();
}

Status WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) {
    return UnavailableError("cannot write " + path.string() + ": " +
                            std::strerror(errno));
  }
  f << text;
  f.close();
  if (!f) return UnavailableError("write failed: " + path.string());
  return Status::Ok();
}

std::string EpisodesCsv(const EvalResult& r) {
  std::ostringstream os;
  os << "episode,seed,return,length,env_frames,lap_finished,off_playfield,"
        "tiles_visited,tiles_total,tile_fraction,missed_tiles,action_counts\n";
  for (const EpisodeResult& e : r.episodes) {
    os << e.episode << ',' << e.seed << ',' << Num(e.episode_return) << ','
       << e.length << ',' << e.env_frames << ',' << int{e.lap_finished} << ','
       << int{e.off_playfield} << ',' << e.tiles_visited << ',' << e.tiles_total
       << ',' << Num(e.tile_fraction()) << ',';
    for (size_t i = 0; i < e.missed_tiles.size(); ++i) {
      os << (i > 0 ? " " : "") << e.missed_tiles[i];
    }
    os << ',';
    for (size_t i = 0; i < e.action_counts.size(); ++i) {
      os << (i > 0 ? " " : "") << e.action_counts[i];
    }
    os << '\n';
  }
  return os.str();
}

std::string SamplesCsv(const EvalResult& r) {
  std::ostringstream os;
  os << "episode,step,action,greedy,q,goal_reward,p_learning,"
        "p_introspection_raw,p_introspection_rectified,"
        "p_introspection_normalized,introspection_defined,rollouts,"
        "rollouts_finished,p_monte_carlo,wilson_low,wilson_high,p_success,"
        "p_success_time_fixed,tiles_left_behind,lap_left,p_success_reference\n";
  for (const CalibrationSample& s : r.calibration) {
    os << s.episode << ',' << s.step << ',' << s.action << ',' << int{s.greedy}
       << ',' << Num(s.q) << ',' << Num(s.running_return) << ','
       << Opt(s.p_learning) << ',' << Num(s.p_introspection_raw) << ','
       << Num(s.p_introspection_rectified) << ','
       << Num(s.p_introspection_normalized) << ','
       << int{s.introspection_defined} << ',' << s.rollouts << ','
       << s.rollouts_finished << ',' << Num(s.p_monte_carlo()) << ','
       << Num(s.wilson_low) << ',' << Num(s.wilson_high) << ','
       << Opt(s.p_success) << ',' << Opt(s.p_success_time_fixed) << ','
       << s.tiles_left_behind << ',' << Num(s.lap_left) << ','
       << Opt(s.p_success_reference) << '\n';
  }
  return os.str();
}

void ScoreRows(const std::vector<MethodScore>& scores, const char* subset,
               std::ostringstream* scores_csv, std::ostringstream* bins_csv) {
  for (const MethodScore& m : scores) {
    *scores_csv << m.method << ',' << subset << ',' << m.n << ','
                << Num(m.brier) << ',' << Num(m.ece) << ',' << Opt(m.pearson)
                << ',' << Opt(m.spearman) << '\n';
    for (const ReliabilityBin& b : m.reliability) {
      *bins_csv << m.method << ',' << subset << ',' << Num(b.lower) << ','
                << Num(b.upper) << ',' << b.count << ','
                << Num(b.mean_predicted) << ',' << Num(b.mean_observed) << '\n';
    }
  }
}

// How the laps were driven, from the episodes' counts.
struct DrivingFigures {
  std::optional<double> finished_lap_frames_median;  // none finished: absent
  double braking_step_fraction = 0;  // agent steps on a braking action
};

DrivingFigures Driving(const EvalResult& r) {
  std::vector<double> finished_frames;
  uint64_t braking = 0, steps = 0;
  for (const EpisodeResult& e : r.episodes) {
    if (e.lap_finished) finished_frames.push_back(e.env_frames);
    for (int count : e.action_counts) steps += count;
    braking += e.braking_steps;
  }
  DrivingFigures d;
  if (!finished_frames.empty()) {
    d.finished_lap_frames_median = Summarize(finished_frames).median;
  }
  d.braking_step_fraction = steps > 0 ? double(braking) / steps : 0.0;
  return d;
}

std::string JsonOpt(const std::optional<double>& v) {
  return v.has_value() ? Num(*v) : "null";
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string SummaryJson(const EvalReport& rep) {
  const EvalResult& r = rep.result;
  std::vector<double> returns, tiles;
  int laps = 0;
  for (const EpisodeResult& e : r.episodes) {
    returns.push_back(e.episode_return);
    tiles.push_back(e.tile_fraction());
    laps += e.lap_finished;
  }
  const Summary s = Summarize(returns);
  const Summary t = Summarize(tiles);
  const DrivingFigures d = Driving(r);
  const EvalOptions& o = rep.options;
  std::ostringstream os;
  os << "{\n  \"checkpoint\": " << JsonString(rep.checkpoint)
     << ",\n  \"learner_step\": " << rep.learner_step
     << ",\n  \"q_networks\": " << rep.q_networks
     << ",\n  \"episodes\": " << s.n << ",\n  \"seed_base\": " << o.seed_base
     << ",\n  \"epsilon\": " << Num(o.epsilon)
     << ",\n  \"max_frames\": " << o.max_frames
     << ",\n  \"return_mean\": " << Num(s.mean)
     << ",\n  \"return_std\": " << Num(s.std)
     << ",\n  \"return_median\": " << Num(s.median)
     << ",\n  \"return_min\": " << Num(s.min)
     << ",\n  \"return_max\": " << Num(s.max)
     << ",\n  \"lap_finish_rate\": " << Num(s.n > 0 ? double(laps) / s.n : 0.0)
     << ",\n  \"tile_fraction_mean\": " << Num(t.mean)
     << ",\n  \"finished_lap_frames_median\": "
     << JsonOpt(d.finished_lap_frames_median)
     << ",\n  \"braking_step_fraction\": " << Num(d.braking_step_fraction)
     << ",\n  \"calibration_episodes\": " << o.calibration_episodes
     << ",\n  \"calibration_interval\": " << o.calibration_interval
     << ",\n  \"rollouts_per_action\": " << o.rollouts_per_action
     << ",\n  \"calibration_epsilon\": " << Num(o.calibration_epsilon)
     << ",\n  \"horizon_steps\": " << o.horizon_steps
     << ",\n  \"calibration_pairs\": " << r.calibration.size()
     << ",\n  \"rollout_agent_steps\": " << r.rollout_agent_steps
     << ",\n  \"scores\": [";
  bool first = true;
  for (const auto* set : {&rep.scores_all, &rep.scores_greedy}) {
    const char* subset = set == &rep.scores_all ? "all" : "greedy";
    for (const MethodScore& m : *set) {
      os << (first ? "\n" : ",\n")
         << "    {\"method\": " << JsonString(m.method) << ", \"subset\": \""
         << subset << "\", \"n\": " << m.n << ", \"brier\": " << Num(m.brier)
         << ", \"ece\": " << Num(m.ece)
         << ", \"pearson\": " << JsonOpt(m.pearson)
         << ", \"spearman\": " << JsonOpt(m.spearman) << "}";
      first = false;
    }
  }
  os << (first ? "]" : "\n  ]") << "\n}\n";
  return os.str();
}

std::string Fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

}  // namespace

Status WriteEvalFiles(const std::string& dir, const EvalReport& report) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return UnavailableError("cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  XG_RETURN_IF_ERROR(
      WriteFile(d / "eval_episodes.csv", EpisodesCsv(report.result)));
  XG_RETURN_IF_ERROR(
      WriteFile(d / "calibration_samples.csv", SamplesCsv(report.result)));
  std::ostringstream scores, bins;
  scores << "method,subset,n,brier,ece,pearson,spearman\n";
  bins << "method,subset,bin_lower,bin_upper,count,mean_predicted,"
          "mean_observed\n";
  ScoreRows(report.scores_all, "all", &scores, &bins);
  ScoreRows(report.scores_greedy, "greedy", &scores, &bins);
  XG_RETURN_IF_ERROR(WriteFile(d / "calibration_scores.csv", scores.str()));
  XG_RETURN_IF_ERROR(WriteFile(d / "reliability.csv", bins.str()));
  return WriteFile(d / "eval_summary.json", SummaryJson(report));
}

std::string FormatEvalSummary(const EvalReport& report) {
  const EvalResult& r = report.result;
  std::vector<double> returns, tiles;
  int laps = 0, off = 0;
  for (const EpisodeResult& e : r.episodes) {
    returns.push_back(e.episode_return);
    tiles.push_back(e.tile_fraction());
    laps += e.lap_finished;
    off += e.off_playfield;
  }
  const Summary s = Summarize(returns);
  const Summary t = Summarize(tiles);
  const DrivingFigures d = Driving(r);
  std::ostringstream os;
  os << "evaluation of " << report.checkpoint << " (learner step "
     << report.learner_step
     << (report.q_networks > 1
             ? ", a Q ensemble of " + std::to_string(report.q_networks)
             : std::string())
     << "): " << s.n << " episodes, seeds " << report.options.seed_base << ".."
     << report.options.seed_base + s.n - 1 << ", epsilon "
     << report.options.epsilon << ", unshaped reward, "
     << report.options.max_frames << "-frame limit\n"
     << "  return        mean " << Fixed(s.mean, 1) << "  std "
     << Fixed(s.std, 1) << "  median " << Fixed(s.median, 1) << "  min "
     << Fixed(s.min, 1) << "  max " << Fixed(s.max, 1) << "\n"
     << "  lap finished  " << laps << "/" << s.n << " ("
     << Fixed(100.0 * laps / std::max(1, s.n), 1) << "%), off the playfield "
     << off << "\n"
     << "  tiles         mean fraction " << Fixed(t.mean, 3) << "\n"
     << "  driving       finished laps in "
     << (d.finished_lap_frames_median.has_value()
             ? Fixed(*d.finished_lap_frames_median, 0) + " env frames (median)"
             : std::string("n/a"))
     << ", braking on " << Fixed(100.0 * d.braking_step_fraction, 1)
     << "% of agent steps\n"
     << "  wall time     " << Fixed(r.wall_time_s, 1) << " s\n";
  if (!r.calibration.empty()) {
    os << "calibration: " << r.calibration.size()
       << " (state, action) pairs, K = " << report.options.rollouts_per_action
       << " rollouts each at epsilon " << report.options.calibration_epsilon
       << ", " << r.rollout_agent_steps << " rollout agent steps\n";
    os << "  " << std::left << std::setw(36) << "method" << std::setw(8)
       << "subset" << std::setw(6) << "n" << std::setw(9) << "Brier"
       << std::setw(9) << "ECE10" << std::setw(9) << "Pearson"
       << "Spearman\n";
    auto opt = [](const std::optional<double>& v) {
      return v.has_value() ? Fixed(*v, 3) : std::string("n/a");
    };
    for (const auto* set : {&report.scores_all, &report.scores_greedy}) {
      const char* subset = set == &report.scores_all ? "all" : "greedy";
      for (const MethodScore& m : *set) {
        os << "  " << std::left << std::setw(36) << m.method << std::setw(8)
           << subset << std::setw(6) << m.n << std::setw(9) << Fixed(m.brier, 4)
           << std::setw(9) << Fixed(m.ece, 4) << std::setw(9) << opt(m.pearson)
           << opt(m.spearman) << "\n";
      }
    }
  }
  return os.str();
}

}  // namespace xgdrl::eval
