#include "transport/envelope.h"

#include <gtest/gtest.h>

namespace xgdrl::transport {
namespace {

TEST(EnvelopeTest, EncodeStampsVersionAndRoundTrips) {
  proto::Envelope e;
  e.set_request_id(42);
  e.mutable_sample_request()->set_batch_size(64);
  const std::string bytes = EncodeEnvelope(e);
  auto decoded = DecodeEnvelope(bytes.data(), bytes.size(), 1 << 20);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(decoded->protocol_version(), kProtocolVersion);
  EXPECT_EQ(decoded->request_id(), 42u);
  EXPECT_EQ(decoded->sample_request().batch_size(), 64u);
}

TEST(EnvelopeTest, RejectsWrongVersion) {
  proto::Envelope e;
  e.set_protocol_version(kProtocolVersion + 1);
  e.mutable_control()->set_command(proto::Control::STATS);
  const std::string bytes = e.SerializeAsString();
  auto decoded = DecodeEnvelope(bytes.data(), bytes.size(), 1 << 20);
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(decoded.status().message().find("protocol version 2"),
            std::string::npos);
}

TEST(EnvelopeTest, RejectsGarbageEmptyBodyAndOversize) {
  const std::string garbage = "\xff\xff\xff\xff\x0f garbage";
  EXPECT_EQ(
      DecodeEnvelope(garbage.data(), garbage.size(), 1 << 20).status().code(),
      StatusCode::kInvalidArgument);
  proto::Envelope empty;
  const std::string no_body = EncodeEnvelope(empty);
  EXPECT_NE(DecodeEnvelope(no_body.data(), no_body.size(), 1 << 20)
                .status()
                .message()
                .find("without a body"),
            std::string::npos);
  proto::Envelope big;
  big.mutable_weights()->set_network(std::string(2000, 'w'));
  const std::string bytes = EncodeEnvelope(big);
  EXPECT_FALSE(DecodeEnvelope(bytes.data(), bytes.size(), 1000).ok());
}

TEST(EnvelopeTest, ErrorReplyCarriesTheStatus) {
  proto::Envelope e =
      MakeErrorEnvelope(7, DeadlineExceededError("rate limiter"));
  EXPECT_EQ(e.request_id(), 7u);
  Status s = StatusFromErrorReply(e.error());
  EXPECT_EQ(s.code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(s.message(), "rate limiter");
}

}  // namespace
}  // namespace xgdrl::transport
