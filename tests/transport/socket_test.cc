#include "transport/socket.h"

#include <gtest/gtest.h>

namespace xgdrl::transport {
namespace {

using std::chrono::milliseconds;

struct Pair {
  Socket router;
  Socket dealer;
};

Pair BindPair(Context* context, SocketOptions router_options = {}) {
  auto router = Socket::Create(context, SocketKind::kRouter, router_options);
  EXPECT_TRUE(router.ok()) << router.status();
  EXPECT_TRUE(router->Bind("tcp://127.0.0.1:*").ok());
  auto endpoint = router->LastEndpoint();
  EXPECT_TRUE(endpoint.ok());
  EXPECT_NE(endpoint->find("tcp://127.0.0.1:"), std::string::npos);
  auto dealer = Socket::Create(context, SocketKind::kDealer);
  EXPECT_TRUE(dealer.ok());
  EXPECT_TRUE(dealer->Connect(*endpoint).ok());
  return {std::move(router).value(), std::move(dealer).value()};
}

TEST(SocketTest, DealerRouterRoundTripWithIdentity) {
  Context context;
  Pair p = BindPair(&context);
  ASSERT_TRUE(p.dealer.Send("hello").ok());
  auto got = p.router.ReceiveRouted(milliseconds(5000));
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->frames.size(), 1u);
  EXPECT_EQ(got->frames[0].to_string(), "hello");
  ASSERT_TRUE(p.router.SendTo(got->identity, "world").ok());
  auto reply = p.dealer.Receive(milliseconds(5000));
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ((*reply)[0].to_string(), "world");
}

TEST(SocketTest, ReceiveTimesOutWithDeadlineExceeded) {
  Context context;
  Pair p = BindPair(&context);
  auto got = p.dealer.Receive(milliseconds(20));
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.status().code(), StatusCode::kDeadlineExceeded);
}

TEST(SocketTest, RouterMandatoryRejectsUnknownPeer) {
  Context context;
  Pair p = BindPair(&context);
  Status s = p.router.SendTo("nobody", "x");
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << s;
}

TEST(SocketTest, OversizedMessageIsDroppedAndTheServerKeepsServing) {
  Context context;
  SocketOptions small;
  small.max_message_bytes = 1024;
  Pair p = BindPair(&context, small);
  ASSERT_TRUE(p.dealer.Send(std::string(4096, 'x')).ok());
  // The router disconnects that peer instead of allocating the message.
  auto got = p.router.ReceiveRouted(milliseconds(200));
  EXPECT_EQ(got.status().code(), StatusCode::kDeadlineExceeded);
  // A second, well-behaved client is still served.
  auto endpoint = p.router.LastEndpoint();
  auto good = Socket::Create(&context, SocketKind::kDealer);
  ASSERT_TRUE(good.ok());
  ASSERT_TRUE(good->Connect(*endpoint).ok());
  ASSERT_TRUE(good->Send("small").ok());
  auto ok = p.router.ReceiveRouted(milliseconds(5000));
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->frames[0].to_string(), "small");
}

TEST(SocketTest, BadEndpointIsAStatus) {
  Context context;
  auto s = Socket::Create(&context, SocketKind::kRouter);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->Bind("nonsense://x").code(), StatusCode::kUnavailable);
}

TEST(SocketTest, PollReportsOnlyReadableSockets) {
  Context context;
  Pair a = BindPair(&context);
  Pair b = BindPair(&context);
  ASSERT_TRUE(b.dealer.Send("x").ok());
  std::vector<bool> ready;
  // Wait until b's message arrives; a stays silent.
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(
        PollReadable({&a.router, &b.router}, milliseconds(50), &ready).ok());
    if (ready[1]) break;
  }
  EXPECT_FALSE(ready[0]);
  EXPECT_TRUE(ready[1]);
}

}  // namespace
}  // namespace xgdrl::transport
