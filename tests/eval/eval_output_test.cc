// The evaluator's files: the episodes table and the summary's figures, from a
// hand-made report whose answers are known.
#include "eval/eval_output.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/file_read.h"
#include "env/action.h"
#include "gtest/gtest.h"

namespace xgdrl::eval {
namespace {

// Writes the report's files into a fresh TempDir()/dir_name and reads back
// `file`.
StatusOr<std::string> WrittenFile(const EvalReport& report,
                                  const std::string& dir_name,
                                  const std::string& file) {
  const std::string dir = ::testing::TempDir() + "/" + dir_name;
  std::filesystem::remove_all(dir);
  XG_RETURN_IF_ERROR(WriteEvalFiles(dir, report));
  return ReadSmallRegularFile(dir + "/" + file, 1 << 20);
}

EpisodeResult Episode(int index, bool finished, int frames,
                      std::vector<int> counts) {
  EpisodeResult e;
  e.episode = index;
  e.seed = 1000000 + index;
  e.episode_return = finished ? 930 : 880;
  e.length = frames / 4;
  e.env_frames = frames;
  e.lap_finished = finished;
  e.tiles_total = 300;
  e.tiles_visited = finished ? 300 : 297;
  if (!finished) e.missed_tiles = {140, 141, 142};
  const env::DiscreteActionSet paper;
  for (size_t a = 0; a < counts.size(); ++a) {
    if (paper.Brakes(static_cast<int>(a))) e.braking_steps += counts[a];
  }
  e.action_counts = std::move(counts);
  return e;
}

// Actions 0-2 and 6-8 brake (env/action.h); each episode has 12 counts.
EvalReport ThreeEpisodes() {
  EvalReport r;
  r.checkpoint = "runs/x/best.ckpt";
  r.learner_step = 42;
  r.result.episodes.push_back(
      Episode(0, true, 700, {1, 0, 0, 0, 0, 0, 0, 0, 0, 9, 0, 0}));
  r.result.episodes.push_back(
      Episode(1, false, 1000, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 10}));
  r.result.episodes.push_back(
      Episode(2, true, 760, {0, 0, 0, 0, 0, 0, 0, 4, 0, 0, 6, 0}));
  return r;
}

TEST(EvalOutputTest, SummaryGivesTheFinishedLapMedianAndTheBrakingShare) {
  const auto written =
      WrittenFile(ThreeEpisodes(), "eval_output_summary", "eval_summary.json");
  ASSERT_TRUE(written.ok()) << written.status();
  const std::string& json = *written;
  EXPECT_NE(json.find("\"lap_finish_rate\": 0.66666666666666663"),
            std::string::npos)
      << json;
  // Finished laps 700 and 760; the unfinished 1000 does not count.
  EXPECT_NE(json.find("\"finished_lap_frames_median\": 730"), std::string::npos)
      << json;
  // 1 + 4 braking steps of 30.
  EXPECT_NE(json.find("\"braking_step_fraction\": 0.16666666666666666"),
            std::string::npos)
      << json;
  const std::string text = FormatEvalSummary(ThreeEpisodes());
  EXPECT_NE(text.find("finished laps in 730 env frames (median), braking on "
                      "16.7% of agent steps"),
            std::string::npos)
      << text;
}

TEST(EvalOutputTest, NoFinishedLapGivesNullNotZero) {
  EvalReport r = ThreeEpisodes();
  r.result.episodes.erase(r.result.episodes.begin());
  r.result.episodes.pop_back();
  const auto written = WrittenFile(r, "eval_output_none", "eval_summary.json");
  ASSERT_TRUE(written.ok()) << written.status();
  const std::string& json = *written;
  EXPECT_NE(json.find("\"finished_lap_frames_median\": null"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"braking_step_fraction\": 0,"), std::string::npos)
      << json;
  EXPECT_NE(FormatEvalSummary(r).find("finished laps in n/a"),
            std::string::npos);
}

TEST(EvalOutputTest, EpisodesCsvListsMissedTilesAndActionCounts) {
  const auto written =
      WrittenFile(ThreeEpisodes(), "eval_output_csv", "eval_episodes.csv");
  ASSERT_TRUE(written.ok()) << written.status();
  std::istringstream csv(*written);
  std::string header, first, second;
  std::getline(csv, header);
  std::getline(csv, first);
  std::getline(csv, second);
  EXPECT_EQ(header,
            "episode,seed,return,length,env_frames,lap_finished,off_playfield,"
            "tiles_visited,tiles_total,tile_fraction,missed_tiles,"
            "action_counts");
  EXPECT_EQ(first,
            "0,1000000,930,175,700,1,0,300,300,1,,1 0 0 0 0 0 0 0 0 9 0 0");
  EXPECT_EQ(second,
            "1,1000001,880,250,1000,0,0,297,300,0.98999999999999999,"
            "140 141 142,0 0 0 0 0 0 0 0 0 0 0 10");
}

TEST(EvalOutputTest, UnwritableDirectoryIsAnError) {
  const std::string file = ::testing::TempDir() + "/eval_output_file";
  std::ofstream(file) << "x";
  EXPECT_FALSE(WriteEvalFiles(file + "/sub", ThreeEpisodes()).ok());
}

}  // namespace
}  // namespace xgdrl::eval
