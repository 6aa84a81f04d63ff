#include "env/track_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>

namespace xgdrl::env {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/xgdrl_track_io_" + name;
}

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

TEST(TrackIoTest, RoundTripIsExact) {
  StatusOr<Track> t = GenerateTrack(0);
  ASSERT_TRUE(t.ok());
  const std::string path = TempPath("roundtrip.json");
  ASSERT_TRUE(WriteTrackJson(*t, path).ok());
  StatusOr<Track> back = ReadTrackJson(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->num_tiles(), t->num_tiles());
  EXPECT_EQ(back->seed, std::optional<uint64_t>(0));
  for (int i = 0; i < t->num_tiles(); ++i) {
    EXPECT_EQ(back->points[i].alpha, t->points[i].alpha);
    EXPECT_EQ(back->points[i].beta, t->points[i].beta);
    EXPECT_EQ(back->points[i].x, t->points[i].x);
    EXPECT_EQ(back->points[i].y, t->points[i].y);
  }
  EXPECT_EQ(back->border, t->border);
}

TEST(TrackIoTest, LargeSeedSurvives) {
  StatusOr<Track> t = GenerateTrack(18446744073709551615ULL);
  ASSERT_TRUE(t.ok());
  const std::string path = TempPath("bigseed.json");
  ASSERT_TRUE(WriteTrackJson(*t, path).ok());
  StatusOr<Track> back = ReadTrackJson(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->seed, std::optional<uint64_t>(18446744073709551615ULL));
}

// What Python's json.dump({"tiles": ..., "track": ...}) writes.
TEST(TrackIoTest, ReadsPythonStyleJson) {
  StatusOr<Track> t = GenerateTrack(5);
  ASSERT_TRUE(t.ok());
  std::string text =
      "{\"tiles\": " + std::to_string(t->num_tiles()) + ", \"track\": [";
  char buf[128];
  for (int i = 0; i < t->num_tiles(); ++i) {
    const TrackPoint& p = t->points[i];
    std::snprintf(buf, sizeof(buf), "%s[%.17g, %.17g, %.17g, %.17g]",
                  i ? ", " : "", p.alpha, p.beta, p.x, p.y);
    text += buf;
  }
  text += "]}";
  StatusOr<Track> back = ReadTrackJson(WriteText("python.json", text));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_FALSE(back->seed.has_value());
  EXPECT_EQ(back->points[10].x, t->points[10].x);
  EXPECT_EQ(back->border, t->border);
}

void ExpectError(const std::string& name, const std::string& text,
                 const std::string& needle) {
  const std::string path = WriteText(name, text);
  StatusOr<Track> t = ReadTrackJson(path);
  ASSERT_FALSE(t.ok()) << name;
  EXPECT_NE(t.status().message().find(path), std::string::npos) << t.status();
  EXPECT_NE(t.status().message().find(needle), std::string::npos) << t.status();
}

TEST(TrackIoTest, MalformedFilesGiveClearErrors) {
  StatusOr<Track> t = GenerateTrack(0);
  ASSERT_TRUE(t.ok());
  const std::string good = TempPath("good.json");
  ASSERT_TRUE(WriteTrackJson(*t, good).ok());
  std::ifstream in(good);
  const std::string full((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
  ExpectError("truncated.json", full.substr(0, full.size() / 2), "JSON");
  ExpectError("empty.json", "", "JSON");
  ExpectError("notjson.json", "tiles = 3", "JSON");
  ExpectError("notiles.json", "{\"track\": []}", "\"tiles\"");
  ExpectError("notrack.json", "{\"tiles\": 3}", "\"track\"");
  ExpectError("mismatch.json", "{\"tiles\": 2, \"track\": [[0,0,0,0]]}",
              "has 1 points");
  ExpectError("shortrow.json", "{\"tiles\": 1, \"track\": [[0,0,0]]}",
              "point 0");
  ExpectError("text.json", "{\"tiles\": 1, \"track\": [[0,0,\"a\",0]]}",
              "non-numeric");
  ExpectError("badseed.json",
              "{\"seed\": \"x1\", \"tiles\": 1, \"track\": [[0,0,0,0]]}",
              "seed");
  ExpectError("fewpoints.json", "{\"tiles\": 1, \"track\": [[0,0,0,0]]}",
              "at least 8");
  StatusOr<Track> missing = ReadTrackJson(TempPath("does_not_exist.json"));
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

TEST(TrackIoTest, PipesDevicesAndHugeFilesAreRefusedWithoutBlocking) {
  const std::string fifo = TempPath("track.fifo");
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // No writer ever opens the FIFO: a blocking open would hang here.
  StatusOr<Track> t = ReadTrackJson(fifo);
  EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument) << t.status();
  EXPECT_NE(t.status().message().find("not a regular file"), std::string::npos);
  std::remove(fifo.c_str());
  EXPECT_EQ(ReadTrackJson("/dev/zero").status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadTrackJson(::testing::TempDir()).status().code(),
            StatusCode::kInvalidArgument);
  const std::string huge =
      WriteText("huge.json", std::string(kMaxTrackJsonBytes + 1, ' '));
  EXPECT_EQ(ReadTrackJson(huge).status().code(), StatusCode::kOutOfRange);
}

TEST(TrackIoTest, ParsesFromMemoryAsFromTheFile) {
  StatusOr<Track> t = GenerateTrack(5);
  ASSERT_TRUE(t.ok());
  const std::string path = TempPath("memory.json");
  ASSERT_TRUE(WriteTrackJson(*t, path).ok());
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
  StatusOr<Track> back = ParseTrackJson(text, "inline");
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->points.size(), t->points.size());
  EXPECT_EQ(back->points[7].x, t->points[7].x);
  StatusOr<Track> bad = ParseTrackJson("{\"tiles\": 3}", "inline");
  EXPECT_NE(bad.status().message().find("inline"), std::string::npos);
}

}  // namespace
}  // namespace xgdrl::env
