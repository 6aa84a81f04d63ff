// xgdrl-learner-bench: the learner's update rate without sockets. Builds a
// SampleBatch as the replay sends it (PNG frames, 4 distinct frames per item
// as uniform sampling from a large table gives), then times: envelope parse,
// decode to float stacks, the Q+P update, and the whole update.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <vector>

#include "common/flags.h"
#include "common/seed.h"
#include "common/tool_main.h"
#include "learner/async_decoder.h"
#include "learner/batch_decoder.h"
#include "learner/learner.h"
#include "learner/update_core.h"
#include "transport/config_loader.h"
#include "transport/envelope.h"
#include "transport/frame_codec.h"

namespace xgdrl::learner {
namespace {

using Clock = std::chrono::steady_clock;

// A road-like frame: smooth gradient, a band and a little noise, so that
// PNG sizes are in the range of real CarRacing frames.
std::vector<uint8_t> BenchFrame(uint32_t size, uint64_t id) {
  std::vector<uint8_t> px(size_t{size} * size);
  uint64_t state = DeriveSeed(id, {0xbe});
  for (uint32_t y = 0; y < size; ++y) {
    for (uint32_t x = 0; x < size; ++x) {
      state = MixSeed(state);
      const int band = (x + id) % size > size / 3 && (x + id) % size < size / 2;
      px[y * size + x] =
          static_cast<uint8_t>(100 + 60 * band + (y / 8) * 2 + (state & 3));
    }
  }
  return px;
}

// A replay of `capacity` PNG frames with handles [base, base + capacity):
// each update inserts one frame (the oldest is evicted) and samples `items`
// transitions uniformly, each referring to stack + 1 consecutive frames,
// every distinct frame sent once per batch, as xgdrl-replay does.
class BenchReplay {
 public:
  BenchReplay(const proto::RunConfig& config, uint64_t capacity)
      : config_(config), capacity_(capacity) {
    for (uint64_t h = 0; h < capacity_; ++h) frames_.push_back(Encode(h));
  }

  void Insert() {
    frames_.pop_front();
    frames_.push_back(Encode(base_ + capacity_));
    ++base_;
  }

  proto::SampleBatch Sample(int items, uint64_t* rng) {
    const uint32_t stack = config_.env().frame_stack();
    proto::SampleBatch batch;
    std::map<uint64_t, uint32_t> index;
    auto frame_index = [&](uint64_t handle) {
      auto [it, added] = index.emplace(handle, batch.frames_size());
      if (added) *batch.add_frames() = frames_[handle - base_];
      return it->second;
    };
    for (int i = 0; i < items; ++i) {
      *rng = MixSeed(*rng);
      const uint64_t first = base_ + *rng % (capacity_ - stack);
      proto::SampledItem* item = batch.add_items();
      item->set_key(first);
      for (uint32_t f = 0; f < stack; ++f) {
        item->add_obs_frame_indices(frame_index(first + f));
        item->add_next_obs_frame_indices(frame_index(first + f + 1));
      }
      item->set_action(
          static_cast<uint32_t>(first % config_.env().num_actions()));
      item->set_reward(0.5f);
      item->set_terminal(first % 50 == 0);
      item->set_importance_weight(1.0f);
      // As an actor of the solve preset sends them (its success network
      // takes the time and the lap left).
      item->set_step(static_cast<uint32_t>(first % 250));
      item->set_bootstrap_steps(
          config_.learner().n_step() > 1 ? config_.learner().n_step() : 1);
      item->set_lap_left(static_cast<float>(first % 100) / 100.0f);
      item->set_next_lap_left(static_cast<float>(first % 100) / 100.0f);
    }
    batch.set_table_size(capacity_);
    return batch;
  }

 private:
  proto::Frame Encode(uint64_t handle) const {
    const uint32_t size = config_.env().frame_size();
    const auto px = BenchFrame(size, handle);
    proto::Frame frame;
    XG_CHECK(transport::EncodeGrayFrame(
                 px.data(), size, size, proto::FRAME_PNG_GRAY8,
                 config_.actor().png_compression(), &frame)
                 .ok());
    frame.set_frame_id(handle);
    return frame;
  }

  const proto::RunConfig& config_;
  uint64_t capacity_;
  uint64_t base_ = 0;
  std::deque<proto::Frame> frames_;
};

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Ms(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-learner-bench",
                "Times the learner update (parse, decode, Q+P step) on "
                "synthetic replay batches; prints updates/s.");
  transport::ConfigFlags config_flags;
  transport::RegisterConfigFlags(&flags, &config_flags);
  int64_t iterations = 100;
  int64_t warmup_updates = 100;
  flags.AddInt("iterations", &iterations, "timed updates");
  flags.AddInt("warmup", &warmup_updates,
               "untimed updates first (fill the decoder's frame cache)");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  XG_ASSIGN_OR_RETURN(proto::RunConfig config,
                      transport::LoadConfig(config_flags));
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  XG_RETURN_IF_ERROR(transport::ValidateLearnerConfig(config));
  const proto::LearnerConfig& l = config.learner();
  const int q_items = static_cast<int>(l.batch_size());
  const bool own = l.train_p() && l.p_own_batch();
  const int items = q_items * (own ? 2 : 1);

  nn::ThreadPool pool(std::max<int>(1, static_cast<int>(l.num_threads())));
  XG_ASSIGN_OR_RETURN(CoreConfig core_config, CoreConfigFromRunConfig(config));
  XG_ASSIGN_OR_RETURN(auto core, UpdateCore::Create(core_config, &pool));
  // Cached as the learner caches (DecoderCacheFrames).
  BatchDecoder decoder(transport::StateSpecOf(config), &pool,
                       DecoderCacheFrames(config));
  BenchReplay replay(config,
                     std::max<uint64_t>(config.replay().capacity(),
                                        4 * config.env().frame_stack()));
  uint64_t rng = DeriveSeed(config.seed(), {0xbe4c});
  std::string wire;
  size_t frames_sent = 0;

  DecodedBatch batch;
  std::vector<float> td;
  double parse_ms = 0, decode_ms = 0, step_ms = 0;
  double cpu_s = 0;  // this thread's CPU time in the timed phases
  // One insert, then the next sample batch as the replay sends it.
  auto next_wire = [&] {
    replay.Insert();
    proto::Envelope envelope;
    *envelope.mutable_sample_batch() = replay.Sample(items, &rng);
    frames_sent += envelope.sample_batch().frames_size();
    wire = transport::EncodeEnvelope(std::move(envelope));
  };
  auto one = [&](bool timed) -> Status {
    next_wire();
    const double c0 = ThreadCpuSeconds();
    const Clock::time_point t0 = Clock::now();
    XG_ASSIGN_OR_RETURN(
        proto::Envelope received,
        transport::DecodeEnvelope(wire.data(), wire.size(), wire.size()));
    const Clock::time_point t1 = Clock::now();
    XG_RETURN_IF_ERROR(decoder.Decode(received.sample_batch(), &batch));
    const Clock::time_point t2 = Clock::now();
    XG_ASSIGN_OR_RETURN(
        UpdateCore::Result r,
        core->Step(batch, q_items, own ? q_items : 0, q_items, &td));
    (void)r;
    const Clock::time_point t3 = Clock::now();
    if (timed) {
      cpu_s += ThreadCpuSeconds() - c0;
      parse_ms += Ms(t1 - t0);
      decode_ms += Ms(t2 - t1);
      step_ms += Ms(t3 - t2);
    }
    return Status::Ok();
  };
  // Warm-up long enough to fill the decoder's cache as a running learner's.
  for (int64_t i = 0; i < warmup_updates; ++i) XG_RETURN_IF_ERROR(one(false));
  const uint64_t misses0 = decoder.cache_misses();
  const uint64_t hits0 = decoder.cache_hits();
  frames_sent = 0;
  for (int64_t i = 0; i < iterations; ++i) XG_RETURN_IF_ERROR(one(true));
  const double total_ms = parse_ms + decode_ms + step_ms;
  const double n = static_cast<double>(iterations);
  const uint64_t misses = decoder.cache_misses() - misses0;
  const uint64_t hits = decoder.cache_hits() - hits0;
  std::printf(
      "config %s: batch %d (Q) + %s, minibatch %u, %d threads, replay of %llu "
      "frames, %.0f frames (%zu KB) per SampleBatch\n",
      config.name().c_str(), q_items,
      !l.train_p() ? "no P"
      : own        ? "own batch (P)"
                   : "shared batch (P)",
      l.minibatch_size(), pool.num_threads(),
      static_cast<unsigned long long>(config.replay().capacity()),
      frames_sent / n, wire.size() / 1024);
  std::printf("decoder cache: %.1f%% hits (%.1f frames inflated per update)\n",
              100.0 * hits / std::max<uint64_t>(1, hits + misses), misses / n);
  std::printf("per update: parse %.2f ms, decode %.2f ms, Q+P step %.2f ms\n",
              parse_ms / n, decode_ms / n, step_ms / n);
  std::printf(
      "learner updates/s: %.1f (%lld updates, %.2f s of learner work; "
      "replay-side batch building excluded)\n",
      1000.0 * n / total_ms, static_cast<long long>(iterations),
      total_ms / 1000.0);
  std::printf(
      "this thread's CPU time: %.1f ms per update, i.e. %.1f "
      "updates/s on an otherwise idle core\n",
      1000.0 * cpu_s / n, n / cpu_s);

  // The learner's loop (learner.cc): the next batch is parsed and decoded on
  // AsyncDecoder's thread while this one trains. Same replay, own decoder
  // cache (warmed up as above); batch building stays outside the clock.
  AsyncDecoder async(transport::StateSpecOf(config),
                     DecoderCacheFrames(config));
  auto parse_and_start = [&]() -> Status {
    XG_ASSIGN_OR_RETURN(
        proto::Envelope received,
        transport::DecodeEnvelope(wire.data(), wire.size(), wire.size()));
    async.Start(std::move(*received.mutable_sample_batch()));
    return Status::Ok();
  };
  next_wire();
  XG_RETURN_IF_ERROR(parse_and_start());
  XG_ASSIGN_OR_RETURN(const DecodedBatch* current, async.Finish());
  double pipelined_ms = 0;
  for (int64_t i = 0; i < warmup_updates + iterations; ++i) {
    next_wire();
    const Clock::time_point t0 = Clock::now();
    XG_RETURN_IF_ERROR(parse_and_start());
    XG_ASSIGN_OR_RETURN(
        UpdateCore::Result r,
        core->Step(*current, q_items, own ? q_items : 0, q_items, &td));
    (void)r;
    XG_ASSIGN_OR_RETURN(current, async.Finish());
    if (i >= warmup_updates) pipelined_ms += Ms(Clock::now() - t0);
  }
  std::printf(
      "pipelined (decode beside the step, as xgdrl-learner runs): %.2f ms "
      "per update, %.1f updates/s: %.2fx the serial loop's time\n",
      pipelined_ms / n, 1000.0 * n / pipelined_ms, pipelined_ms / total_ms);
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::learner

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-learner-bench",
                            [&] { return xgdrl::learner::Main(argc, argv); });
}
