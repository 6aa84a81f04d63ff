#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "monitoring/actor_state_publisher.h"
#include "monitoring/explain_wire.h"
#include "monitoring/report_sender.h"
#include "monitoring/resource_reporter.h"
#include "transport/frame_codec.h"

namespace xgdrl::monitoring {
namespace {

// Nobody listens here (port 9 is "discard"; connects fail or hang).
constexpr const char* kDeadEndpoint = "tcp://127.0.0.1:9";

TEST(ReportSenderTest, NeverBlocksAndBoundsWhatItHoldsWhenThePeerIsDown) {
  ReportSenderOptions options;
  options.endpoint = kDeadEndpoint;
  options.max_queue = 4;
  options.send_hwm = 2;
  auto sender = ReportSender::Create(options);
  ASSERT_TRUE(sender.ok());
  int accepted = 0;
  for (int i = 0; i < 2000; ++i) {
    proto::ExplainEnvelope e;
    e.mutable_resource_report()->set_role("actor");
    accepted += (*sender)->Enqueue(std::move(e)) ? 1 : 0;
  }
  EXPECT_GT((*sender)->dropped(), 0u);
  // ZeroMQ holds at most the pipe's high-water mark for the absent peer.
  EXPECT_LE((*sender)->sent(), 2u * options.send_hwm);
  // Every message is accounted for: the refused ones are dropped at once,
  // the accepted ones are sent or dropped by the thread within a bounded
  // wait (it never blocks on the absent peer).
  EXPECT_GE((*sender)->dropped(), uint64_t(2000 - accepted));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((*sender)->sent() + (*sender)->dropped() < 2000 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ((*sender)->sent() + (*sender)->dropped(), 2000u);
  sender->reset();  // joins without waiting for the peer
}

TEST(ResourceReporterTest, ReportCarriesTheSample) {
  ResourceUsage u;
  u.pid = 42;
  u.cpu_percent = 12.5;
  u.rss_bytes = 1000;
  u.peak_rss_bytes = 2000;
  u.vms_bytes = 3000;
  u.threads = 4;
  const proto::ResourceReport r = ResourceReporter::ToReport(u, "learner", 1);
  EXPECT_EQ(r.role(), "learner");
  EXPECT_EQ(r.role_index(), 1u);
  EXPECT_EQ(r.pid(), 42u);
  EXPECT_EQ(r.cpu_percent(), 12.5);
  EXPECT_EQ(r.rss_bytes(), 1000u);
  EXPECT_EQ(r.peak_rss_bytes(), 2000u);
  EXPECT_EQ(r.vms_bytes(), 3000u);
  EXPECT_EQ(r.threads(), 4u);
}

TEST(ResourceReporterTest, MaybeReportHonoursThePeriodAndNeverStalls) {
  ResourceReporterOptions options;
  options.endpoint = kDeadEndpoint;
  options.role = "replay";
  options.period_s = 3600;
  auto reporter = ResourceReporter::Create(options);
  ASSERT_TRUE(reporter.ok());
  for (int i = 0; i < 100; ++i) ASSERT_TRUE((*reporter)->MaybeReport().ok());
  EXPECT_EQ((*reporter)->reports(), 1u);  // the first, then the period
  for (int i = 0; i < 50; ++i) ASSERT_TRUE((*reporter)->ReportNow().ok());
  EXPECT_EQ((*reporter)->reports(), 51u);
  EXPECT_FALSE(ResourceReporter::Create({kDeadEndpoint, "", 0, 1, {}}).ok());
  EXPECT_FALSE(ResourceReporter::Create({kDeadEndpoint, "x", 0, 0, {}}).ok());
}

TEST(ActorStatePublisherTest, DueEveryPeriodOnTheInjectedClock) {
  using Clock = std::chrono::steady_clock;
  Clock::time_point now{};
  ActorStatePublisherOptions options;
  options.endpoint = kDeadEndpoint;
  options.period_s = 0.25;
  options.clock = [&now] { return now; };
  auto publisher = ActorStatePublisher::Create(options);
  ASSERT_TRUE(publisher.ok());
  EXPECT_TRUE((*publisher)->Due());
  ActorStateData data;
  data.frames.assign(3, std::vector<uint8_t>(96 * 96, 7));
  (*publisher)->Publish(data);
  EXPECT_FALSE((*publisher)->Due());
  now += std::chrono::milliseconds(249);
  EXPECT_FALSE((*publisher)->Due());
  now += std::chrono::milliseconds(1);
  EXPECT_TRUE((*publisher)->Due());
  EXPECT_EQ((*publisher)->published(), 1u);
}

TEST(ActorStatePublisherTest, BuildsPngFramesAndTheSnapshot) {
  ActorStatePublisherOptions options;
  options.actor_id = 3;
  options.incarnation = 2;
  ActorStateData data;
  for (int f = 0; f < 3; ++f) {
    std::vector<uint8_t> frame(96 * 96);
    for (size_t i = 0; i < frame.size(); ++i) frame[i] = uint8_t(i * (f + 1));
    data.frames.push_back(frame);
  }
  data.track_seed = 77;
  data.actions = {1, 2, 3};
  data.env.set_frame_skip(3);
  data.epsilon = 0.5;
  data.episode = 4;
  data.step = 3;
  data.weights_version = 9;
  data.running_return = 1.5;
  auto state = ActorStatePublisher::BuildState(options, data);
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_EQ(state->actor_id(), 3u);
  EXPECT_EQ(state->incarnation(), 2u);
  ASSERT_EQ(state->frames_size(), 3);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(state->frames(f).encoding(), proto::FRAME_PNG_GRAY8);
    std::vector<uint8_t> back;
    ASSERT_TRUE(
        transport::DecodeGrayFrame(state->frames(f), 96, 96, &back).ok());
    EXPECT_EQ(back, data.frames[f]);
  }
  EXPECT_EQ(state->snapshot().track_seed(), 77u);
  EXPECT_EQ(state->snapshot().actions_size(), 3);
  EXPECT_EQ(state->snapshot().env().frame_skip(), 3u);
  EXPECT_EQ(state->weights_version(), 9u);
  data.frames[1].pop_back();
  EXPECT_EQ(ActorStatePublisher::BuildState(options, data).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(ExplainWireTest, RoundTripAndRejections) {
  proto::ExplainEnvelope e;
  e.set_request_id(5);
  e.mutable_status_request();
  const std::string bytes = EncodeExplainEnvelope(e);
  auto back = DecodeExplainEnvelope(bytes.data(), bytes.size(), 1024);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->request_id(), 5u);
  EXPECT_EQ(back->protocol_version(), kExplainProtocolVersion);
  EXPECT_FALSE(DecodeExplainEnvelope(bytes.data(), bytes.size(), 2).ok());
  EXPECT_FALSE(DecodeExplainEnvelope("\xff\xff", 2, 1024).ok());
  const std::string empty = EncodeExplainEnvelope({});
  EXPECT_FALSE(DecodeExplainEnvelope(empty.data(), empty.size(), 1024).ok());
  const proto::ExplainEnvelope error =
      MakeExplainError(9, NotFoundError("no such actor"));
  EXPECT_EQ(error.error().code(), "NOT_FOUND");
  EXPECT_EQ(error.request_id(), 9u);
}

}  // namespace
}  // namespace xgdrl::monitoring
