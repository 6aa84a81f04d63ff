// xgdrl-replay-bench: in-process replay throughput on synthetic CarRacing-like
// 96x96 gray frames (grass, a winding road, the car, the dashboard bar).
// Prints PNG encode rate, insert rate, sample rate and bytes per stored
// transition. Rates are wall-clock on this machine.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <vector>

#include "common/flags.h"
#include "common/tool_main.h"
#include "replay/replay_service.h"
#include "replay/table.h"
#include "transport/curve.h"
#include "transport/envelope.h"
#include "transport/frame_codec.h"

namespace xgdrl::replay {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A frame of a road seen from above, scrolled by `t` agent steps.
std::vector<uint8_t> SyntheticFrame(int size, int t) {
  cv::Mat img(size, size, CV_8UC1, cv::Scalar(150));
  // Grass squares, as CarRacing draws them.
  const int cell = size / 6;
  for (int y = -cell; y < size + cell; y += cell) {
    for (int x = 0; x < size; x += cell) {
      if (((x + y) / cell) % 2 == 0) {
        const int yy = y + (t * 2) % cell;
        cv::rectangle(img, cv::Rect(x, yy, cell, cell), cv::Scalar(160),
                      cv::FILLED);
      }
    }
  }
  std::vector<cv::Point> road;
  for (int y = 0; y <= size; y += 8) {
    const double c = size / 2 + 20 * std::sin(0.05 * (y + 3 * t));
    road.emplace_back(static_cast<int>(c - 14), y);
  }
  for (int y = size; y >= 0; y -= 8) {
    const double c = size / 2 + 20 * std::sin(0.05 * (y + 3 * t));
    road.emplace_back(static_cast<int>(c + 14), y);
  }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{road}, cv::Scalar(105));
  cv::rectangle(img, cv::Rect(size / 2 - 2, size * 2 / 3, 5, 9), cv::Scalar(76),
                cv::FILLED);
  const int bar = size / 8;
  cv::rectangle(img, cv::Rect(0, size - bar, size, bar), cv::Scalar(0),
                cv::FILLED);
  cv::rectangle(img, cv::Rect(4, size - bar + 2, 2 + t % 20, 3),
                cv::Scalar(255), cv::FILLED);
  return std::vector<uint8_t>(img.data, img.data + size_t(size) * size);
}

// The same inserts and samples through a ReplayService on loopback TCP (the
// service on its own thread, one DEALER client keeping `window` requests in
// flight).
Status BenchSocket(const TableOptions& options,
                   const std::vector<proto::TransitionChunk>& chunks,
                   int64_t transitions, int64_t batch, int64_t batches,
                   int window, bool curve) {
  Table table(options);
  proto::ReplayConfig config;
  config.set_max_message_bytes(64 << 20);
  config.set_max_batch_size(static_cast<uint32_t>(batch));
  config.set_max_pending_sample_requests(16);
  config.set_sndhwm(100);
  config.set_rcvhwm(100);
  transport::Context context;
  if (curve) {
    XG_ASSIGN_OR_RETURN(transport::CurveSettings keys,
                        transport::EphemeralCurveSettings());
    XG_RETURN_IF_ERROR(context.UseCurve(std::move(keys)));
  }
  XG_ASSIGN_OR_RETURN(auto service,
                      ReplayService::Create(config, "tcp://127.0.0.1:*", &table,
                                            &context, &std::cerr));
  std::atomic<bool> stop{false};
  Status served;
  std::thread server(
      [&] { served = service->Run([&] { return stop.load(); }); });
  XG_ASSIGN_OR_RETURN(
      transport::Socket client,
      transport::Socket::Create(&context, transport::SocketKind::kDealer));
  XG_RETURN_IF_ERROR(client.Connect(service->endpoint()));
  // Sends requests[i] keeping `window` in flight; checks every reply.
  auto run = [&](size_t count, auto make_request, auto check_reply) -> Status {
    size_t sent = 0, received = 0;
    while (received < count) {
      while (sent < count && sent - received < static_cast<size_t>(window)) {
        proto::Envelope e = make_request(sent);
        e.set_request_id(sent++);
        XG_RETURN_IF_ERROR(transport::SendEnvelope(&client, std::move(e)));
      }
      XG_ASSIGN_OR_RETURN(
          proto::Envelope reply,
          transport::ReceiveEnvelope(&client, std::chrono::seconds(10),
                                     size_t{64} << 20));
      if (reply.has_error()) {
        return transport::StatusFromErrorReply(reply.error());
      }
      XG_RETURN_IF_ERROR(check_reply(reply));
      ++received;
    }
    return Status::Ok();
  };
  auto insert_start = Clock::now();
  Status inserted = run(
      chunks.size(),
      [&](size_t i) {
        proto::Envelope e;
        *e.mutable_transition_chunk() = chunks[i];
        return e;
      },
      [](const proto::Envelope& r) {
        return r.chunk_ack().result() == proto::ChunkAck::STORED
                   ? Status::Ok()
                   : InternalError("chunk not stored");
      });
  const double insert_s = Seconds(insert_start);
  auto sample_start = Clock::now();
  Status sampled = inserted.ok()
                       ? run(
                             static_cast<size_t>(batches),
                             [&](size_t) {
                               proto::Envelope e;
                               e.mutable_sample_request()->set_batch_size(
                                   static_cast<uint32_t>(batch));
                               e.mutable_sample_request()->set_timeout_ms(1000);
                               return e;
                             },
                             [&](const proto::Envelope& r) {
                               return r.sample_batch().items_size() == batch
                                          ? Status::Ok()
                                          : InternalError("short batch");
                             })
                       : inserted;
  const double sample_s = Seconds(sample_start);
  stop = true;
  server.join();
  XG_RETURN_IF_ERROR(sampled);
  XG_RETURN_IF_ERROR(served);
  std::cout << "socket insert: " << transitions / insert_s
            << " transitions/s (loopback TCP, window " << window << ")\n";
  std::cout << "socket sample: " << batches / sample_s
            << " batches/s = " << batches * batch / sample_s
            << " transitions/s\n";
  return Status::Ok();
}

// Frames from a directory of images (e.g. `xgdrl-env rollout --frames DIR`),
// converted to gray and resized to size x size, in file name order.
StatusOr<std::vector<std::vector<uint8_t>>> LoadFrames(const std::string& dir,
                                                       int size) {
  std::vector<std::string> paths;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    if (entry.path().extension() == ".png") paths.push_back(entry.path());
  }
  if (error)
    return NotFoundError("cannot list " + dir + ": " + error.message());
  std::sort(paths.begin(), paths.end());
  std::vector<std::vector<uint8_t>> frames;
  for (const std::string& path : paths) {
    cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) return InvalidArgumentError("cannot read " + path);
    if (gray.rows != size || gray.cols != size) {
      cv::resize(gray, gray, cv::Size(size, size), 0, 0, cv::INTER_AREA);
    }
    frames.emplace_back(gray.data, gray.data + size_t(size) * size);
  }
  if (frames.empty()) return NotFoundError("no .png files in " + dir);
  return frames;
}

Status Main(int argc, char** argv) {
  FlagSet flags(
      "xgdrl-replay-bench",
      "Measures replay insert/sample rates and bytes per transition.");
  int64_t transitions = 20000, capacity = 5000, batch = 64, batches = 2000;
  int64_t stack = 3, size = 96, chunk = 50, png_level = 6, episode = 300;
  bool prioritized = false, socket = false, curve = false;
  int64_t in_flight = 8;
  flags.AddInt("transitions", &transitions, "transitions to insert");
  flags.AddInt("capacity", &capacity, "table capacity (transitions)");
  flags.AddInt("batch", &batch, "sample batch size");
  flags.AddInt("batches", &batches, "sample batches to draw");
  flags.AddInt("stack", &stack, "frames per state");
  flags.AddInt("frame-size", &size, "frame side in pixels");
  flags.AddInt("chunk", &chunk, "transitions per chunk");
  flags.AddInt("png-level", &png_level, "PNG compression 0..9");
  flags.AddInt("episode", &episode, "agent steps per synthetic episode");
  flags.AddBool("prioritized", &prioritized, "prioritized sampler");
  std::string frames_dir;
  flags.AddString("frames-dir", &frames_dir,
                  "use these PNG frames (cycled) instead of synthetic ones");
  flags.AddBool("socket", &socket,
                "also measure through the ZeroMQ service on loopback");
  flags.AddInt("window", &in_flight, "socket mode: requests in flight");
  flags.AddBool("curve", &curve,
                "socket mode: CURVE-encrypted and authenticated, as "
                "run_local_cluster.sh --secure");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }

  TableOptions options;
  options.capacity = capacity;
  options.prioritized = prioritized;
  options.min_size_to_sample = 1;
  options.state.frame_stack = static_cast<int>(stack);
  options.state.frame_size = static_cast<int>(size);
  XG_RETURN_IF_ERROR(ValidateStateSpec(options.state, "--"));
  options.max_chunk_transitions = chunk;
  options.max_batch_size = batch;
  options.png_level = png_level;
  Table table(options);

  std::vector<std::vector<uint8_t>> real_frames;
  if (!frames_dir.empty()) {
    XG_ASSIGN_OR_RETURN(real_frames, LoadFrames(frames_dir, size));
  }
  auto frame_pixels = [&](int t) {
    return real_frames.empty() ? SyntheticFrame(size, t)
                               : real_frames[t % real_frames.size()];
  };
  // Build the actor-side chunks first (PNG encoding is the actor's cost).
  std::vector<proto::TransitionChunk> chunks;
  auto encode_start = Clock::now();
  uint64_t frame_id = 0, frames_encoded = 0, sequence = 0;
  std::vector<uint64_t> window;             // the current stack, oldest first
  std::map<uint64_t, proto::Frame> recent;  // encoded frames of the stack
  proto::TransitionChunk current;
  auto add_frame = [&](int t) {
    proto::Frame* f = current.add_frames();
    const auto pixels = frame_pixels(t);
    Status s = transport::EncodeGrayFrame(pixels.data(), size, size,
                                          proto::FRAME_PNG_GRAY8, png_level, f);
    XG_CHECK(s.ok()) << s;
    f->set_frame_id(frame_id);
    recent[frame_id] = *f;
    if (frame_id > static_cast<uint64_t>(stack)) {
      recent.erase(frame_id - stack - 1);
    }
    ++frames_encoded;
    return frame_id++;
  };
  int step = 0;
  for (int64_t i = 0; i < transitions; ++i) {
    if (current.transitions_size() == 0) {
      current.set_actor_id(1);
      current.set_sequence(sequence++);
      // Self-contained chunk: resend the frames of the current stack.
      std::vector<uint64_t> distinct = window;
      distinct.erase(std::unique(distinct.begin(), distinct.end()),
                     distinct.end());
      for (uint64_t id : distinct) *current.add_frames() = recent.at(id);
    }
    if (step == 0) window.assign(stack, add_frame(0));
    std::vector<uint64_t> next(window.begin() + 1, window.end());
    next.push_back(add_frame(step + 1));
    proto::Transition* tr = current.add_transitions();
    for (uint64_t id : window) tr->add_obs_frame_ids(id);
    for (uint64_t id : next) tr->add_next_obs_frame_ids(id);
    tr->set_action(i % 12);
    tr->set_reward(0.5f);
    tr->set_step(step);
    window = next;
    if (++step == episode) {
      tr->set_terminal(true);
      step = 0;
      window.clear();
    }
    if (current.transitions_size() == chunk) {
      chunks.push_back(std::move(current));
      current.Clear();
    }
  }
  if (current.transitions_size() > 0) chunks.push_back(std::move(current));
  const double encode_s = Seconds(encode_start);

  auto insert_start = Clock::now();
  for (const auto& c : chunks) {
    auto ack = table.InsertChunk(c);
    if (!ack.ok()) return ack.status();
    XG_CHECK(ack->result() == proto::ChunkAck::STORED) << ack->result();
  }
  const double insert_s = Seconds(insert_start);

  auto sample_start = Clock::now();
  uint64_t batch_bytes = 0;
  for (int64_t b = 0; b < batches; ++b) {
    XG_ASSIGN_OR_RETURN(proto::SampleBatch sampled,
                        table.Sample(static_cast<uint32_t>(batch)));
    batch_bytes += sampled.ByteSizeLong();
  }
  const double sample_s = Seconds(sample_start);

  const proto::ReplayStats stats = table.Stats();
  std::cout << "frames " << size << "x" << size << " gray ("
            << (real_frames.empty() ? std::string("synthetic")
                                    : std::to_string(real_frames.size()) +
                                          " from " + frames_dir)
            << "), stack " << stack << ", chunk " << chunk << ", capacity "
            << capacity << (prioritized ? ", prioritized" : ", uniform")
            << "\n";
  std::cout << "png encode: " << frames_encoded / encode_s << " frames/s ("
            << frames_encoded << " frames, actor side)\n";
  std::cout << "insert: " << transitions / insert_s << " transitions/s ("
            << chunks.size() << " chunks)\n";
  std::cout << "sample: " << batches / sample_s
            << " batches/s = " << batches * batch / sample_s
            << " transitions/s (batch " << batch << ", "
            << batch_bytes / batches << " bytes/batch serialized)\n";
  std::cout << "stored: " << stats.size() << " transitions, " << stats.frames()
            << " frames, " << stats.bytes_per_transition()
            << " bytes/transition (naive "
            << "float stack pair: " << 2 * stack * size * size * 4
            << " bytes)\n";
  if (socket) {
    XG_RETURN_IF_ERROR(BenchSocket(options, chunks, transitions, batch, batches,
                                   static_cast<int>(in_flight), curve));
  }
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::replay

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-replay-bench",
                            [&] { return xgdrl::replay::Main(argc, argv); });
}
