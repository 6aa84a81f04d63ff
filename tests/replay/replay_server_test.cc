// Integration tests: a real xgdrl-replay process on loopback TCP.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <tuple>

#include "tests/replay/chunk_builder.h"
#include "tests/util/child_process.h"
#include "transport/envelope.h"
#include "transport/frame_codec.h"
#include "transport/socket.h"

namespace xgdrl::replay {
namespace {

using std::chrono::milliseconds;
using testing::ChunkBuilder;
using testing::FramePixels;

constexpr uint32_t kStack = 3;  // smoke preset
constexpr uint32_t kSize = 16;  // overridden below to keep frames small

// The server binary as a child process; stdout is read to learn its port.
class ServerProcess {
 public:
  // `flags` go before the single --set list, which ends with `overrides`.
  explicit ServerProcess(std::vector<std::string> flags,
                         std::vector<std::string> overrides = {})
      : process_(Args(flags, overrides)) {}

  // Reads stdout (at most 20 s) until a line containing `marker`; returns
  // the rest of it ("" if none came).
  std::string WaitForLine(const std::string& marker) {
    auto line = process_.ReadLineWith(marker, std::chrono::seconds(20));
    return line ? line->substr(line->find(marker) + marker.size()) : "";
  }

  std::string Endpoint() { return WaitForLine("listening on "); }

  // Waits (at most 20 s) for the process to exit by itself; returns its
  // exit status, or -1 if it had to be killed or died of a signal.
  int Wait() { return ExitOf(process_.Wait(20)); }

  // Sends SIGTERM and returns the exit status (or -1, as Wait).
  int Terminate() { return ExitOf(process_.Stop(SIGTERM, 60)); }

 private:
  static std::vector<std::string> Args(
      const std::vector<std::string>& flags,
      const std::vector<std::string>& overrides) {
    std::vector<std::string> args = {XGDRL_REPLAY_BIN, "--config",
                                     "orchestration/configs/smoke.textproto",
                                     "--endpoint", "tcp://127.0.0.1:*"};
    args.insert(args.end(), flags.begin(), flags.end());
    for (const char* a :
         {"--set", "env.frame_size=16", "replay.samples_per_insert=0",
          "replay.min_size_to_sample=1"}) {
      args.push_back(a);
    }
    args.insert(args.end(), overrides.begin(), overrides.end());
    return args;
  }
  static int ExitOf(int code) { return code >= 128 ? -1 : code; }

  xgdrl::testing::ChildProcess process_;
};

class Client {
 public:
  Client(transport::Context* context, const std::string& endpoint)
      : socket_(std::move(
            transport::Socket::Create(context, transport::SocketKind::kDealer)
                .value())) {
    XG_CHECK(socket_.Connect(endpoint).ok());
  }
  proto::Envelope Call(proto::Envelope request, int timeout_ms = 20000) {
    request.set_request_id(++request_id_);
    XG_CHECK(transport::SendEnvelope(&socket_, request).ok());
    return Receive(timeout_ms);
  }
  proto::Envelope Receive(int timeout_ms = 20000) {
    auto reply = transport::ReceiveEnvelope(&socket_, milliseconds(timeout_ms),
                                            64 << 20);
    XG_CHECK(reply.ok()) << reply.status();
    return *reply;
  }
  proto::ChunkAck Insert(const proto::TransitionChunk& chunk) {
    proto::Envelope e;
    *e.mutable_transition_chunk() = chunk;
    proto::Envelope reply = Call(e);
    EXPECT_TRUE(reply.has_chunk_ack()) << reply.DebugString();
    return reply.chunk_ack();
  }
  proto::ReplayStats Stats() {
    proto::Envelope e;
    e.mutable_control()->set_command(proto::Control::STATS);
    return Call(e).replay_stats();
  }
  transport::Socket& socket() { return socket_; }

 private:
  transport::Socket socket_;
  uint64_t request_id_ = 0;
};

std::vector<uint8_t> ExpectedStack(
    const google::protobuf::RepeatedField<uint64_t>& ids) {
  std::vector<uint8_t> out;
  for (uint64_t id : ids) {
    auto p = FramePixels(id, kSize);
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

// A server told to bind beyond loopback without CURVE does not start; with
// --insecure it does (docs/security.md).
TEST(ReplayServerSecurityTest, RefusesToBindBeyondLoopbackWithoutCurve) {
  const std::string log = ::testing::TempDir() + "/replay_insecure_" +
                          std::to_string(getpid()) + ".log";
  {
    xgdrl::testing::ChildProcess refused(
        {XGDRL_REPLAY_BIN, "--config", "orchestration/configs/smoke.textproto",
         "--endpoint", "tcp://0.0.0.0:*"},
        log);
    EXPECT_EQ(refused.Wait(20), 1);
  }
  const std::string text = xgdrl::testing::ReadFile(log);
  EXPECT_NE(text.find("beyond loopback without CURVE"), std::string::npos)
      << text;
  EXPECT_NE(text.find("--insecure"), std::string::npos) << text;
  ServerProcess open({"--endpoint", "tcp://0.0.0.0:*", "--insecure"});
  EXPECT_NE(open.Endpoint(), "");
  EXPECT_EQ(open.Terminate(), 0);
}

TEST(ReplayServerTest, TransitionsSentOverTheSocketEqualTransitionsStored) {
  ServerProcess server({});
  const std::string endpoint = server.Endpoint();
  ASSERT_NE(endpoint.find("tcp://127.0.0.1:"), std::string::npos);
  transport::Context context;
  // Two actors; every transition is remembered by (actor, episode, step).
  std::map<std::tuple<uint32_t, uint32_t, uint32_t>, proto::Transition> sent;
  for (uint32_t actor_id : {1u, 2u}) {
    Client actor(&context, endpoint);
    ChunkBuilder builder(actor_id, 0, kStack, kSize);
    proto::TransitionChunk last;
    for (int c = 0; c < 5; ++c) {
      last = builder.MakeChunk(10, 7);
      for (const auto& t : last.transitions()) {
        sent[{actor_id, t.episode(), t.step()}] = t;
      }
      proto::ChunkAck ack = actor.Insert(last);
      EXPECT_EQ(ack.result(), proto::ChunkAck::STORED);
      EXPECT_EQ(ack.sequence(), static_cast<uint64_t>(c));
    }
    // A resend (lost ack) is acknowledged but not stored twice.
    EXPECT_EQ(actor.Insert(last).result(), proto::ChunkAck::DUPLICATE);
  }
  Client learner(&context, endpoint);
  proto::ReplayStats stats = learner.Stats();
  EXPECT_EQ(stats.size(), 100u);
  EXPECT_EQ(stats.inserts(), 100u);
  ASSERT_EQ(stats.actors_size(), 2);
  EXPECT_EQ(stats.actors(0).transitions(), 50u);
  EXPECT_EQ(stats.actors(1).duplicates(), 1u);
  EXPECT_GT(stats.bytes_per_transition(), 0);

  proto::Envelope request;
  request.mutable_sample_request()->set_batch_size(200);
  request.mutable_sample_request()->set_timeout_ms(1000);
  proto::Envelope reply = learner.Call(request);
  ASSERT_TRUE(reply.has_sample_batch()) << reply.DebugString();
  ASSERT_EQ(reply.sample_batch().items_size(), 200);
  for (const proto::SampledItem& item : reply.sample_batch().items()) {
    auto it = sent.find({item.actor_id(), item.episode(), item.step()});
    ASSERT_NE(it, sent.end());
    const proto::Transition& t = it->second;
    EXPECT_EQ(item.action(), t.action());
    EXPECT_EQ(item.reward(), t.reward());
    EXPECT_EQ(item.terminal(), t.terminal());
    std::vector<uint8_t> obs, next;
    ASSERT_TRUE(transport::DecodeStack(reply.sample_batch(),
                                       item.obs_frame_indices(), kSize, kSize,
                                       &obs)
                    .ok());
    ASSERT_TRUE(transport::DecodeStack(reply.sample_batch(),
                                       item.next_obs_frame_indices(), kSize,
                                       kSize, &next)
                    .ok());
    EXPECT_EQ(obs, ExpectedStack(t.obs_frame_ids()));
    EXPECT_EQ(next, ExpectedStack(t.next_obs_frame_ids()));
  }
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ReplayServerTest, BadMessagesGetErrorRepliesWhileAGoodClientIsServed) {
  ServerProcess server({});
  const std::string endpoint = server.Endpoint();
  transport::Context context;
  Client bad(&context, endpoint);
  Client good(&context, endpoint);
  ChunkBuilder builder(1, 0, kStack, kSize);

  ASSERT_TRUE(bad.socket().Send("\x08\x01\xff\xff garbage bytes").ok());
  proto::Envelope r1 = bad.Receive();
  ASSERT_TRUE(r1.has_error());
  EXPECT_EQ(r1.error().code(), "INVALID_ARGUMENT");

  proto::Envelope wrong;
  wrong.mutable_control()->set_command(proto::Control::STATS);
  wrong.set_protocol_version(transport::kProtocolVersion + 7);
  ASSERT_TRUE(bad.socket().Send(wrong.SerializeAsString()).ok());
  proto::Envelope r2 = bad.Receive();
  ASSERT_TRUE(r2.has_error());
  EXPECT_NE(r2.error().message().find("protocol version 8"), std::string::npos);

  // The good client is served between the bad messages.
  EXPECT_EQ(good.Insert(builder.MakeChunk(5, 100)).result(),
            proto::ChunkAck::STORED);

  proto::Envelope bad_chunk;
  *bad_chunk.mutable_transition_chunk() = builder.MakeChunk(5, 100);
  bad_chunk.mutable_transition_chunk()->mutable_transitions(0)->set_action(99);
  proto::Envelope r3 = bad.Call(bad_chunk);
  ASSERT_TRUE(r3.has_error());
  EXPECT_NE(r3.error().message().find("action 99"), std::string::npos);

  std::vector<zmq::message_t> two;
  two.emplace_back(3);
  two.emplace_back(3);
  ASSERT_TRUE(bad.socket().Send(std::move(two)).ok());
  EXPECT_TRUE(bad.Receive().has_error());

  proto::ReplayStats stats = good.Stats();
  EXPECT_EQ(stats.size(), 5u);
  EXPECT_EQ(stats.rejected_messages(), 4u);
  EXPECT_EQ(server.Terminate(), 0);
}

TEST(ReplayServerTest, HeldSampleIsAnsweredAfterInsertOrExpires) {
  ServerProcess server({}, {"replay.min_size_to_sample=20"});
  const std::string endpoint = server.Endpoint();
  transport::Context context;
  Client learner(&context, endpoint);
  Client actor(&context, endpoint);
  ChunkBuilder builder(1, 0, kStack, kSize);

  proto::Envelope quick;
  quick.mutable_sample_request()->set_batch_size(4);
  quick.mutable_sample_request()->set_timeout_ms(50);
  proto::Envelope expired = learner.Call(quick);
  ASSERT_TRUE(expired.has_error());
  EXPECT_EQ(expired.error().code(), "DEADLINE_EXCEEDED");

  proto::Envelope patient = quick;
  patient.mutable_sample_request()->set_timeout_ms(20000);
  patient.set_request_id(77);
  ASSERT_TRUE(transport::SendEnvelope(&learner.socket(), patient).ok());
  EXPECT_EQ(actor.Insert(builder.MakeChunk(10, 100)).result(),
            proto::ChunkAck::STORED);
  EXPECT_EQ(actor.Insert(builder.MakeChunk(10, 100)).result(),
            proto::ChunkAck::STORED);
  proto::Envelope batch = learner.Receive();
  EXPECT_EQ(batch.request_id(), 77u);
  ASSERT_TRUE(batch.has_sample_batch()) << batch.DebugString();
  EXPECT_EQ(batch.sample_batch().items_size(), 4);
  EXPECT_EQ(server.Terminate(), 0);
}

// Writes `token` to a fresh file and returns its path.
std::string WriteTokenFile(const std::string& name, const std::string& token) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << token << "\n";
  return path;
}

TEST(ReplayServerTest, ControlCommandsNeedTheRunsToken) {
  const std::string requested =
      ::testing::TempDir() + "/replay_server_test_token.ckpt";
  std::remove(requested.c_str());
  {
    // No token configured: CHECKPOINT and SHUTDOWN are refused, STATS not.
    ServerProcess server({});
    transport::Context context;
    Client peer(&context, server.Endpoint());
    for (auto command :
         {proto::Control::CHECKPOINT, proto::Control::SHUTDOWN}) {
      proto::Envelope e;
      e.mutable_control()->set_command(command);
      e.mutable_control()->set_path(requested);
      e.mutable_control()->set_token("guess");
      const proto::Envelope reply = peer.Call(e);
      ASSERT_TRUE(reply.has_error()) << reply.DebugString();
      EXPECT_EQ(reply.error().code(), "PERMISSION_DENIED");
    }
    EXPECT_NE(access(requested.c_str(), F_OK), 0);
    EXPECT_EQ(peer.Stats().size(), 0u);  // still serving
  }
  const std::string token_file = WriteTokenFile("replay_token", "s3cret");
  ServerProcess server({}, {"endpoints.control_token_file=" + token_file});
  transport::Context context;
  Client peer(&context, server.Endpoint());
  proto::Envelope wrong;
  wrong.mutable_control()->set_command(proto::Control::SHUTDOWN);
  wrong.mutable_control()->set_token("s3creT");
  const proto::Envelope refused = peer.Call(wrong);
  ASSERT_TRUE(refused.has_error()) << refused.DebugString();
  EXPECT_EQ(refused.error().code(), "PERMISSION_DENIED");
  EXPECT_EQ(peer.Stats().size(), 0u);  // the wrong token did not stop it
  proto::Envelope checkpoint;
  checkpoint.mutable_control()->set_command(proto::Control::CHECKPOINT);
  checkpoint.mutable_control()->set_path(requested);
  checkpoint.mutable_control()->set_token("s3cret");
  const proto::Envelope ack = peer.Call(checkpoint);
  ASSERT_TRUE(ack.has_control_ack()) << ack.DebugString();
  EXPECT_EQ(access(requested.c_str(), R_OK), 0);
}

TEST(ReplayServerTest, AControlTokenFileThatIsNotARegularFileIsAStartError) {
  const std::string fifo = ::testing::TempDir() + "/replay_token_fifo";
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  ServerProcess server({}, {"endpoints.control_token_file=" + fifo});
  // It exits at once with the invalid-input status (a FIFO would have
  // blocked the open) and never binds.
  EXPECT_EQ(server.Wait(), 2);
  std::remove(fifo.c_str());
}

// Finding 8 of the "Reliability" issue: a kill -9 of the replay lost every
// insert since the last clean stop (12,299 of them acknowledged). With the
// chunk log, a restart has every acknowledged transition back.
TEST(ReplayServerTest, AKilledReplayKeepsEveryAcknowledgedChunk) {
  const std::string wal = ::testing::TempDir() + "/replay_server_test_" +
                          std::to_string(getpid()) + ".wal";
  std::remove(wal.c_str());
  ChunkBuilder builder(6, 1, kStack, kSize);
  proto::TransitionChunk last;
  {
    ServerProcess server({}, {"replay.chunk_log_path=" + wal});
    transport::Context context;
    Client actor(&context, server.Endpoint());
    for (int c = 0; c < 5; ++c) {
      last = builder.MakeChunk(7, 5);
      ASSERT_EQ(actor.Insert(last).result(), proto::ChunkAck::STORED);
    }
  }  // SIGKILL: no checkpoint is written
  ServerProcess restarted({}, {"replay.chunk_log_path=" + wal});
  EXPECT_EQ(restarted.WaitForLine("chunk log "),
            wal +
                ": 5 chunks re-inserted (0 refused, 0 torn bytes dropped); "
                "35 transitions");
  transport::Context context;
  Client actor(&context, restarted.Endpoint());
  EXPECT_EQ(actor.Stats().size(), 35u);
  EXPECT_EQ(actor.Insert(last).result(), proto::ChunkAck::DUPLICATE);
  std::remove(wal.c_str());
}

TEST(ReplayServerTest, CheckpointOnRequestAndOnSigtermThenRestore) {
  const std::string path = ::testing::TempDir() + "/replay_server_test.ckpt";
  const std::string requested = path + ".requested";
  std::remove(path.c_str());
  std::remove(requested.c_str());
  ChunkBuilder builder(4, 1, kStack, kSize);
  proto::TransitionChunk last;
  const std::string token_file = WriteTokenFile("replay_token2", "t0ken");
  {
    ServerProcess server({"--checkpoint", path},
                         {"endpoints.control_token_file=" + token_file});
    transport::Context context;
    Client actor(&context, server.Endpoint());
    for (int c = 0; c < 3; ++c) {
      last = builder.MakeChunk(8, 5);
      ASSERT_EQ(actor.Insert(last).result(), proto::ChunkAck::STORED);
    }
    proto::Envelope checkpoint;
    checkpoint.mutable_control()->set_command(proto::Control::CHECKPOINT);
    checkpoint.mutable_control()->set_path(requested);
    checkpoint.mutable_control()->set_token("t0ken");
    proto::Envelope ack = actor.Call(checkpoint);
    ASSERT_TRUE(ack.has_control_ack()) << ack.DebugString();
    EXPECT_EQ(access(requested.c_str(), R_OK), 0);
    EXPECT_EQ(server.Terminate(), 0);  // SIGTERM writes `path`
  }
  ASSERT_EQ(access(path.c_str(), R_OK), 0);
  ServerProcess restored({"--restore", path});
  EXPECT_EQ(restored.WaitForLine("restored "), "24 transitions from " + path);
  transport::Context context;
  Client actor(&context, restored.Endpoint());
  EXPECT_EQ(actor.Stats().size(), 24u);
  // The actor resends its last chunk (ack lost in the restart): ignored.
  EXPECT_EQ(actor.Insert(last).result(), proto::ChunkAck::DUPLICATE);
  EXPECT_EQ(actor.Insert(builder.MakeChunk(8, 5)).result(),
            proto::ChunkAck::STORED);
  EXPECT_EQ(actor.Stats().size(), 32u);
  EXPECT_EQ(restored.Terminate(), 0);
  std::remove(path.c_str());
  std::remove(requested.c_str());
}

}  // namespace
}  // namespace xgdrl::replay
