#include "transport/curve.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "tests/util/handshake_monitor.h"
#include "transport/socket.h"

namespace xgdrl::transport {
namespace {

using std::chrono::milliseconds;

std::string TempDir() {
  char pattern[] = "/tmp/xgdrl-curve-XXXXXX";
  const char* dir = mkdtemp(pattern);
  EXPECT_NE(dir, nullptr);
  return dir;
}

// A cluster's keys: server and client pairs, the client admitted, and a
// stranger whose pair is valid but not admitted.
struct Keys {
  std::string dir = TempDir();
  proto::CurveConfig member, stranger;
  Keys() {
    std::filesystem::create_directory(dir + "/authorized");
    for (const char* name : {"server", "client", "stranger"}) {
      StatusOr<CurveKeyPair> pair = GenerateCurveKeyPair();
      EXPECT_TRUE(pair.ok()) << pair.status();
      EXPECT_TRUE(WriteCurveKeyFiles(dir, name, *pair).ok());
      if (std::string(name) == "client") {
        EXPECT_TRUE(WriteCurvePublicKeyFile(dir + "/authorized", "client",
                                            pair->public_key)
                        .ok());
      }
    }
    member.set_server_key_file(dir + "/server.key_secret");
    member.set_server_public_key_file(dir + "/server.key");
    member.set_client_key_file(dir + "/client.key_secret");
    member.set_authorized_clients_dir(dir + "/authorized");
    stranger = member;
    stranger.set_client_key_file(dir + "/stranger.key_secret");
  }
  ~Keys() { std::filesystem::remove_all(dir); }
};

CurveSettings Load(const proto::CurveConfig& config) {
  StatusOr<std::optional<CurveSettings>> s = LoadCurveSettings(config);
  EXPECT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s.ok() && s->has_value());
  return s.ok() && s->has_value() ? **s : CurveSettings();
}

void WriteFile(const std::string& path, const std::string& text, int mode) {
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
}

TEST(CurveKeysTest, WrittenPairReadsBackWithASecretOnlyItsOwnerReads) {
  Keys keys;
  StatusOr<CurveKeyPair> pair =
      ReadCurveKeyPair(keys.dir + "/server.key_secret");
  ASSERT_TRUE(pair.ok()) << pair.status();
  EXPECT_EQ(pair->public_key.size(), 40u);
  StatusOr<std::string> pub = ReadCurvePublicKey(keys.dir + "/server.key");
  ASSERT_TRUE(pub.ok()) << pub.status();
  EXPECT_EQ(*pub, pair->public_key);
  struct stat st;
  ASSERT_EQ(::stat((keys.dir + "/server.key_secret").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  // The public file has no secret; the pair reader says which file to give.
  StatusOr<CurveKeyPair> wrong = ReadCurveKeyPair(keys.dir + "/server.key");
  EXPECT_EQ(wrong.status().code(), StatusCode::kInvalidArgument);
  // Never overwritten.
  EXPECT_EQ(WriteCurveKeyFiles(keys.dir, "server", *pair).code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ(WriteCurveKeyFiles(keys.dir, "../x", *pair).code(),
            StatusCode::kInvalidArgument);
}

TEST(CurveKeysTest, MalformedMismatchedOrExposedKeyFilesAreRefused) {
  Keys keys;
  StatusOr<CurveKeyPair> a = ReadCurveKeyPair(keys.dir + "/server.key_secret");
  StatusOr<CurveKeyPair> b = ReadCurveKeyPair(keys.dir + "/client.key_secret");
  ASSERT_TRUE(a.ok() && b.ok());
  const std::string bad = keys.dir + "/bad.key_secret";
  WriteFile(bad,
            "public-key = \"" + a->public_key + "\"\nsecret-key = \"" +
                b->secret_key + "\"\n",
            0600);
  EXPECT_EQ(ReadCurveKeyPair(bad).status().code(),
            StatusCode::kInvalidArgument);  // not each other's
  WriteFile(bad, "public-key = \"tooshort\"\n", 0600);
  EXPECT_EQ(ReadCurvePublicKey(bad).status().code(),
            StatusCode::kInvalidArgument);
  WriteFile(bad, "public-key = \"" + a->public_key + "\"\nextra\n", 0600);
  EXPECT_EQ(ReadCurvePublicKey(bad).status().code(),
            StatusCode::kInvalidArgument);
  WriteFile(bad,
            "public-key = \"" + a->public_key + "\"\nsecret-key = \"" +
                a->secret_key + "\"\n",
            0644);
  EXPECT_EQ(ReadCurveKeyPair(bad).status().code(),
            StatusCode::kFailedPrecondition);  // readable by others
  EXPECT_EQ(ReadCurvePublicKey(keys.dir + "/none.key").status().code(),
            StatusCode::kNotFound);
}

TEST(CurveKeysTest, SettingsAreAllOrNothing) {
  Keys keys;
  StatusOr<std::optional<CurveSettings>> none =
      LoadCurveSettings(proto::CurveConfig());
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  proto::CurveConfig partial = keys.member;
  partial.clear_authorized_clients_dir();
  EXPECT_EQ(LoadCurveSettings(partial).status().code(),
            StatusCode::kInvalidArgument);
  const std::string empty = keys.dir + "/empty";
  std::filesystem::create_directory(empty);
  partial = keys.member;
  partial.set_authorized_clients_dir(empty);
  EXPECT_EQ(LoadCurveSettings(partial).status().code(),
            StatusCode::kInvalidArgument);  // nobody could connect
  CurveSettings s = Load(keys.member);
  EXPECT_EQ(s.authorized.size(), 1u);
  EXPECT_EQ(s.authorized.count(s.client.public_key), 1u);
  EXPECT_EQ(s.server_public_key, s.server.public_key);
}

TEST(CurveLoopbackTest, OnlyAddressesNoOtherHostReaches) {
  for (const char* e :
       {"tcp://127.0.0.1:5550", "tcp://127.1.2.3:*", "tcp://localhost:80",
        "tcp://[::1]:9", "ipc:///tmp/x", "inproc://jobs"}) {
    EXPECT_TRUE(IsLoopbackEndpoint(e)) << e;
  }
  for (const char* e :
       {"tcp://*:5550", "tcp://0.0.0.0:5550", "tcp://10.0.0.1:5550",
        "tcp://127.evil.example:1", "tcp://eth0:5550",
        "tcp://127.0.0.1;10.0.0.1:5", "tcp://[::]:5550", "udp://127.0.0.1:1"}) {
    EXPECT_FALSE(IsLoopbackEndpoint(e)) << e;
  }
}

TEST(CurveSocketTest, PlainBindBeyondLoopbackIsRefusedUnlessAllowed) {
  Context plain;
  StatusOr<Socket> router = Socket::Create(&plain, SocketKind::kRouter);
  ASSERT_TRUE(router.ok());
  Status s = router->Bind("tcp://0.0.0.0:*");
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("--insecure"), std::string::npos) << s;
  EXPECT_TRUE(router->Bind("tcp://127.0.0.1:*").ok());
  Context allowed;
  allowed.set_allow_insecure(true);
  StatusOr<Socket> open = Socket::Create(&allowed, SocketKind::kRouter);
  ASSERT_TRUE(open.ok());
  EXPECT_TRUE(open->Bind("tcp://0.0.0.0:*").ok());
}

// A CURVE server, an admitted client, a keyless client and a stranger; the
// two refused ones see their handshakes fail and deliver nothing, while the
// member's messages go both ways.
TEST(CurveSocketTest, ServerAdmitsOnlyListedClientKeys) {
  Keys keys;
  Context server_context, member_context, stranger_context, plain_context;
  ASSERT_TRUE(server_context.UseCurve(Load(keys.member)).ok());
  ASSERT_TRUE(member_context.UseCurve(Load(keys.member)).ok());
  ASSERT_TRUE(stranger_context.UseCurve(Load(keys.stranger)).ok());
  StatusOr<Socket> router =
      Socket::Create(&server_context, SocketKind::kRouter);
  ASSERT_TRUE(router.ok());
  // CURVE may bind beyond loopback; the test connects on loopback only.
  ASSERT_TRUE(router->Bind("tcp://0.0.0.0:*").ok());
  StatusOr<std::string> bound = router->LastEndpoint();
  ASSERT_TRUE(bound.ok());
  const std::string endpoint =
      "tcp://127.0.0.1:" + bound->substr(bound->rfind(':') + 1);

  for (Context* refused : {&plain_context, &stranger_context}) {
    StatusOr<Socket> dealer = Socket::Create(refused, SocketKind::kDealer);
    ASSERT_TRUE(dealer.ok());
    testing::HandshakeMonitor monitor(
        refused->zmq(), dealer->raw(),
        refused == &plain_context ? "plain" : "stranger");
    ASSERT_TRUE(dealer->Connect(endpoint).ok());
    ASSERT_TRUE(dealer->Send("forged").ok());  // queued, never delivered
    // ZAP refuses the stranger's handshake; a keyless peer's fails too, but
    // under load it has been seen to raise no handshake event at all within
    // 60 s. Neither may succeed; the member's message below arrives first.
    if (refused == &stranger_context) {
      EXPECT_EQ(monitor.Next(milliseconds(10000)), -1);
    } else {
      EXPECT_NE(monitor.Next(milliseconds(10000)), 1);
    }
  }
  EXPECT_GE(server_context.curve_refusals(), 1u);  // the stranger, by ZAP

  StatusOr<Socket> member =
      Socket::Create(&member_context, SocketKind::kDealer);
  ASSERT_TRUE(member.ok());
  ASSERT_TRUE(member->Connect(endpoint).ok());
  ASSERT_TRUE(member->Send("hello").ok());
  StatusOr<RoutedMessage> got = router->ReceiveRouted(milliseconds(10000));
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->frames.size(), 1u);
  EXPECT_EQ(got->frames[0].to_string(), "hello");  // the member's, first
  ASSERT_TRUE(router->SendTo(got->identity, "world").ok());
  StatusOr<std::vector<zmq::message_t>> reply =
      member->Receive(milliseconds(10000));
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ((*reply)[0].to_string(), "world");
  EXPECT_EQ(router->ReceiveRouted(milliseconds(200)).status().code(),
            StatusCode::kDeadlineExceeded);
}

TEST(CurveSocketTest, PublisherReachesOnlyAdmittedSubscribers) {
  Keys keys;
  Context server_context, member_context, plain_context;
  ASSERT_TRUE(server_context.UseCurve(Load(keys.member)).ok());
  ASSERT_TRUE(member_context.UseCurve(Load(keys.member)).ok());
  StatusOr<Socket> pub = Socket::Create(&server_context, SocketKind::kPub);
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE(pub->Bind("tcp://127.0.0.1:*").ok());
  const std::string endpoint = pub->LastEndpoint().value();
  StatusOr<Socket> plain = Socket::Create(&plain_context, SocketKind::kSub);
  ASSERT_TRUE(plain.ok());
  testing::HandshakeMonitor plain_monitor(plain_context.zmq(), plain->raw(),
                                          "plain-sub");
  ASSERT_TRUE(plain->Connect(endpoint).ok());
  // Not admitted: a failed handshake, or (seen under load) none at all.
  EXPECT_NE(plain_monitor.Next(milliseconds(10000)), 1);
  StatusOr<Socket> member = Socket::Create(&member_context, SocketKind::kSub);
  ASSERT_TRUE(member.ok());
  testing::HandshakeMonitor member_monitor(member_context.zmq(), member->raw(),
                                           "member-sub");
  ASSERT_TRUE(member->Connect(endpoint).ok());
  ASSERT_EQ(member_monitor.Next(milliseconds(10000)), 1);
  // PUB drops for a subscription not yet known: publish until it arrives.
  StatusOr<std::vector<zmq::message_t>> got = DeadlineExceededError("none");
  for (int i = 0; i < 100 && !got.ok(); ++i) {
    ASSERT_TRUE(pub->Send("weights").ok());
    got = member->Receive(milliseconds(100));
  }
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ((*got)[0].to_string(), "weights");
  EXPECT_EQ(plain->Receive(milliseconds(200)).status().code(),
            StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace xgdrl::transport
