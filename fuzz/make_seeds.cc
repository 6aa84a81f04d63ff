// xgdrl-fuzz-seeds OUT_DIR: writes the seed corpus of every fuzz target
// (OUT_DIR/<target>/seed-*), valid inputs of each format built with the
// project's own encoders, so that the fuzzers start from deep inside each
// decoder. Small by design (tiny networks, 16x16 frames). The committed
// corpus in fuzz/corpus/ was made with it, plus what the fuzzers found.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "env/track.h"
#include "env/track_io.h"
#include "fuzz/fuzz_table.h"
#include "monitoring/explain_wire.h"
#include "nn/adam.h"
#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "nn/io/weights_file.h"
#include "nn/network.h"
#include "replay/table.h"
#include "tests/replay/chunk_builder.h"
#include "transport/envelope.h"
#include "transport/frame_codec.h"

namespace xgdrl::fuzz {
namespace {

namespace fs = std::filesystem;

void Check(const Status& s, const char* what) {
  if (!s.ok()) {
    std::cerr << "xgdrl-fuzz-seeds: " << what << ": " << s << "\n";
    std::exit(1);
  }
}

void Write(const fs::path& dir, const std::string& name,
           const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / ("seed-" + name), std::ios::binary) << bytes;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nn::NetConfig TinyNet(bool sigmoid, int extra_inputs) {
  nn::NetConfig c;
  c.in_channels = 2;
  c.in_size = 16;
  c.convs = {{2, 4, 2, false}};
  c.hidden = 8;
  c.extra_inputs = extra_inputs;
  c.head = sigmoid ? nn::HeadKind::kSigmoid : nn::HeadKind::kLinear;
  return c;
}

std::unique_ptr<nn::Network> MakeNet(const nn::NetConfig& c, uint64_t seed) {
  auto net = nn::Network::Create(c, seed);
  Check(net.status(), "network");
  return std::move(net).value();
}

int Main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: xgdrl-fuzz-seeds OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path scratch = out / "scratch.tmp";
  fs::create_directories(out);

  // Replay inputs: a chunk with an episode end and lap fractions.
  replay::testing::ChunkBuilder actor(3, 1, 2, 16);
  for (uint32_t i = 0; i < 6; ++i) actor.Step(i % 12, 0.5f * i, i == 5);
  proto::TransitionChunk chunk = actor.TakeChunk();
  chunk.mutable_transitions(1)->set_lap_left(0.5f);
  chunk.mutable_transitions(1)->set_next_lap_left(0.49f);
  chunk.mutable_transitions(2)->set_bootstrap_steps(3);
  Write(out / "transition_chunk", "chunk", chunk.SerializeAsString());
  replay::Table table(FuzzTableOptions());
  Check(table.InsertChunk(chunk).status(), "insert");
  auto batch = table.Sample(4);
  Check(batch.status(), "sample");
  Write(out / "sample_batch", "batch", batch->SerializeAsString());
  Check(table.SaveCheckpoint(scratch.string()), "replay checkpoint");
  Write(out / "replay_checkpoint", "table", ReadFile(scratch));

  // Wire envelopes of each kind a server receives.
  auto envelope = [&](const std::string& name, proto::Envelope e) {
    Write(out / "wire_envelope", name, transport::EncodeEnvelope(std::move(e)));
  };
  proto::Envelope e;
  *e.mutable_transition_chunk() = chunk;
  envelope("chunk", e);
  e.Clear();
  e.mutable_sample_request()->set_batch_size(32);
  envelope("sample_request", e);
  e.Clear();
  e.mutable_priority_update()->add_keys(1);
  e.mutable_priority_update()->add_priorities(0.5f);
  envelope("priority_update", e);
  e.Clear();
  e.mutable_control()->set_command(proto::Control::STATS);
  envelope("control", e);
  e.Clear();
  proto::EpisodeStats* stats = e.mutable_episode_stats();
  stats->set_actor_id(1);
  stats->set_episode(4);
  stats->set_episode_return(812.5);
  stats->set_length(230);
  envelope("episode_stats", e);
  e.Clear();
  const auto q = MakeNet(TinyNet(false, 0), 1);
  e.mutable_weights()->set_version(3);
  e.mutable_weights()->set_network(nn::WeightsToProto(*q).SerializeAsString());
  envelope("weights", e);

  // Explainer envelopes.
  auto explain = [&](const std::string& name, proto::ExplainEnvelope x) {
    Write(out / "explain_envelope", name,
          monitoring::EncodeExplainEnvelope(std::move(x)));
  };
  proto::ExplainEnvelope x;
  x.mutable_explain_request()->set_question(proto::WHY_NOT);
  x.mutable_explain_request()->set_action(2);
  x.mutable_explain_request()->mutable_state()->set_actor_id(0);
  explain("why_not", x);
  x.Clear();
  x.mutable_ground_truth_request()->set_rollouts_per_action(4);
  x.mutable_ground_truth_request()->mutable_state()->set_actor_id(1);
  explain("ground_truth", x);
  x.Clear();
  proto::ActorState* state = x.mutable_actor_state();
  state->set_actor_id(1);
  state->set_step(40);
  state->set_lap_left(0.8f);
  *state->add_frames() = batch->frames(0);
  state->mutable_snapshot()->set_track_seed(7);
  state->mutable_snapshot()->add_actions(3);
  explain("actor_state", x);
  x.Clear();
  x.mutable_resource_report()->set_pid(123);
  explain("resource_report", x);

  // Frames: the first byte is (raw ? 0x40 : 0) | (side - 1).
  const std::vector<uint8_t> pixels = replay::testing::FramePixels(5, 16);
  proto::Frame png;
  Check(transport::EncodeGrayFrame(pixels.data(), 16, 16,
                                   proto::FRAME_PNG_GRAY8, 6, &png),
        "png");
  Write(out / "frame_codec", "png16", std::string(1, '\x0f') + png.data());
  Write(out / "frame_codec", "raw16",
        std::string(1, '\x4f') + std::string(pixels.begin(), pixels.end()));

  // Files: a track, the presets, a weights file, a learner checkpoint.
  auto track = env::GenerateTrack(1);
  Check(track.status(), "track");
  Check(env::WriteTrackJson(*track, scratch.string()), "track file");
  Write(out / "track_json", "seed1", ReadFile(scratch));
  for (const char* preset : {"smoke", "paper", "solve"}) {
    Write(out / "config_text", preset,
          ReadFile(fs::path("orchestration/configs") /
                   (std::string(preset) + ".textproto")));
  }
  Check(nn::SaveWeights(scratch.string(), *q), "weights file");
  Write(out / "weights_file", "tiny", ReadFile(scratch));
  nn::LearnerCheckpointFile file;
  file.header.set_learner_step(12);
  nn::Adam adam(nn::AdamConfig{});
  file.q = {nn::CheckpointToProto(*q, adam), nn::WeightsToProto(*q)};
  const auto s = MakeNet(TinyNet(true, 2), 2);
  file.success = nn::CheckpointedNetwork{nn::CheckpointToProto(*s, adam),
                                         nn::WeightsToProto(*s)};
  Check(nn::WriteLearnerCheckpointFile(scratch.string(), file),
        "learner checkpoint");
  Write(out / "learner_checkpoint", "tiny", ReadFile(scratch));
  fs::remove(scratch);
  std::cout << "seeds in " << out << "\n";
  return 0;
}

}  // namespace
}  // namespace xgdrl::fuzz

int main(int argc, char** argv) { return xgdrl::fuzz::Main(argc, argv); }
