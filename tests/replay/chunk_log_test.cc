#include "replay/chunk_log.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <vector>

#include "replay/table.h"
#include "tests/replay/chunk_builder.h"

namespace xgdrl::replay {
namespace {

using testing::ChunkBuilder;

constexpr uint32_t kStack = 3;
constexpr uint32_t kSize = 16;

std::string TempPath(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/xgdrl_chunk_log_" + name +
                           "_" + std::to_string(::getpid());
  std::remove(path.c_str());
  return path;
}

uint64_t FileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<uint64_t>(st.st_size) : 0;
}

// Opens `path`, collecting the recovered chunks.
std::unique_ptr<ChunkLog> OpenCollecting(
    const std::string& path, std::vector<proto::TransitionChunk>* chunks,
    ChunkLog::Recovered* recovered) {
  auto log = ChunkLog::Open(
      path,
      [chunks](const proto::TransitionChunk& c) {
        chunks->push_back(c);
        return Status::Ok();
      },
      recovered);
  XG_CHECK(log.ok()) << log.status();
  return std::move(log).value();
}

TEST(ChunkLogTest, RecordsComeBackWholeAndATornTailIsCut) {
  const std::string path = TempPath("torn");
  ChunkBuilder actor(1, 0, kStack, kSize);
  std::vector<proto::TransitionChunk> written;
  {
    std::vector<proto::TransitionChunk> none;
    ChunkLog::Recovered recovered;
    auto log = OpenCollecting(path, &none, &recovered);
    EXPECT_EQ(recovered.chunks, 0u);
    for (int i = 0; i < 3; ++i) {
      written.push_back(actor.MakeChunk(4, 100));
      ASSERT_TRUE(log->Append(written.back()).ok());
    }
  }
  const uint64_t whole = FileBytes(path);
  {
    // A record cut off mid-write by a kill -9.
    std::ofstream(path, std::ios::app | std::ios::binary)
        .write("\x40\x00\x00", 3);
  }
  std::vector<proto::TransitionChunk> read;
  ChunkLog::Recovered recovered;
  auto log = OpenCollecting(path, &read, &recovered);
  EXPECT_EQ(recovered.chunks, 3u);
  EXPECT_EQ(recovered.torn_bytes, 3u);
  EXPECT_EQ(FileBytes(path), whole);
  ASSERT_EQ(read.size(), 3u);
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].SerializeAsString(), written[i].SerializeAsString());
  }
  // Appends go on after the last whole record; Truncate empties the log.
  ASSERT_TRUE(log->Append(actor.MakeChunk(2, 100)).ok());
  log.reset();
  read.clear();
  log = OpenCollecting(path, &read, &recovered);
  EXPECT_EQ(read.size(), 4u);
  ASSERT_TRUE(log->Truncate().ok());
  log.reset();
  read.clear();
  log = OpenCollecting(path, &read, &recovered);
  EXPECT_TRUE(read.empty());
  std::remove(path.c_str());
}

TEST(ChunkLogTest, AFileThatIsNotAChunkLogIsRefused) {
  const std::string path = TempPath("foreign");
  std::ofstream(path) << "this is not a replay chunk log at all";
  ChunkLog::Recovered recovered;
  auto log = ChunkLog::Open(
      path, [](const proto::TransitionChunk&) { return Status::Ok(); },
      &recovered);
  EXPECT_EQ(log.status().code(), StatusCode::kDataLoss);
  std::remove(path.c_str());
}

// Checkpoint + log = the table before the crash: chunks the checkpoint
// holds come back DUPLICATE, the later ones are stored.
TEST(ChunkLogTest, ACheckpointPlusItsLogRestoresEveryStoredChunk) {
  const std::string ckpt = TempPath("table.ckpt");
  const std::string path = TempPath("table.wal");
  TableOptions o;
  o.capacity = 100;
  o.state.frame_stack = kStack;
  o.state.frame_size = kSize;
  o.min_size_to_sample = 1;
  o.max_chunk_transitions = 100;
  o.max_batch_size = 64;
  o.seed = 3;
  Table before(o);
  ChunkBuilder actor(2, 0, kStack, kSize);
  proto::TransitionChunk last;
  {
    std::vector<proto::TransitionChunk> none;
    ChunkLog::Recovered recovered;
    auto log = OpenCollecting(path, &none, &recovered);
    for (int i = 0; i < 5; ++i) {
      last = actor.MakeChunk(3, 100);
      ASSERT_EQ(before.InsertChunk(last)->result(), proto::ChunkAck::STORED);
      ASSERT_TRUE(log->Append(last).ok());
      if (i == 1) {
        // A checkpoint without emptying the log: its two chunks are in both.
        ASSERT_TRUE(before.SaveCheckpoint(ckpt).ok());
      }
    }
  }
  Table after(o);
  ASSERT_TRUE(after.RestoreCheckpoint(ckpt).ok());
  EXPECT_EQ(after.size(), 6u);
  int stored = 0, duplicates = 0;
  ChunkLog::Recovered recovered;
  auto log = ChunkLog::Open(
      path,
      [&](const proto::TransitionChunk& c) {
        auto ack = after.ReinsertLoggedChunk(c);
        XG_RETURN_IF_ERROR(ack.status());
        (ack->result() == proto::ChunkAck::STORED ? stored : duplicates)++;
        return Status::Ok();
      },
      &recovered);
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(stored, 3);
  EXPECT_EQ(duplicates, 2);
  EXPECT_EQ(after.size(), before.size());
  // The actor resends its last chunk (its ack was lost in the crash).
  EXPECT_EQ(after.InsertChunk(last)->result(), proto::ChunkAck::DUPLICATE);
  std::remove(ckpt.c_str());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace xgdrl::replay
