// Weights/checkpoint serialisation: round trips and every rejection path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "nn/io/proto_convert.h"
#include "nn/io/weights_file.h"
#include "nn/trainer.h"

namespace xgdrl::nn {
namespace {

NetConfig Small(HeadKind head = HeadKind::kLinear) {
  NetConfig c;
  c.in_size = 32;
  c.convs = {{4, 5, 3, true}, {5, 2, 1, true}};
  c.hidden = 10;
  c.num_actions = 4;
  c.head = head;
  return c;
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/xgdrl_nn_io_" + std::to_string(::getpid()) +
         "_" + name;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

struct Fixture {
  std::vector<float> states;
  std::vector<int32_t> actions;
  std::vector<float> targets;
  explicit Fixture(const NetConfig& c, int n = 8) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    states.resize(c.input_size() * n);
    for (float& x : states) x = u(rng);
    for (int i = 0; i < n; ++i) {
      actions.push_back(static_cast<int32_t>(rng() % c.num_actions));
      targets.push_back(u(rng));
    }
  }
  TrainBatch batch() const {
    return {states.data(), actions.data(), targets.data(), nullptr,
            static_cast<int>(actions.size())};
  }
  int n() const { return static_cast<int>(actions.size()); }
};

TEST(WeightsIoTest, FileRoundTripGivesBitwiseIdenticalOutputs) {
  auto a = Network::Create(PaperPConfig(), 1);
  auto b = Network::Create(PaperPConfig(), 2);
  ASSERT_TRUE(a.ok() && b.ok());
  Fixture f(PaperPConfig(), 3);
  const std::string path = TempPath("w.bin");
  ASSERT_TRUE(SaveWeights(path, **a).ok());
  ASSERT_TRUE(LoadWeights(path, b->get()).ok());
  MatrixT<float> ya = (*a)->Forward(f.states.data(), f.n());
  EXPECT_EQ(MatrixT<float>((*b)->Forward(f.states.data(), f.n())), ya);
  auto c = LoadNetwork(path);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ((*c)->config(), PaperPConfig());
  EXPECT_EQ(MatrixT<float>((*c)->Forward(f.states.data(), f.n())), ya);
  std::remove(path.c_str());
}

// The side-input layout is part of the architecture a weights file carries.
TEST(WeightsIoTest, ArchitectureRoundTripKeepsTheSideInputs) {
  NetConfig c = Small(HeadKind::kSigmoid);
  c.extra_inputs = 2;
  c.extras_to_head = true;
  auto back = ArchitectureFromProto(ArchitectureToProto(c));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, c);
  c.extras_to_head = false;
  EXPECT_NE(*back, c);
}

TEST(WeightsIoTest, PackedFloatEncodingRoundTrips) {
  auto a = Network::Create(Small(), 1);
  auto b = Network::Create(Small(), 2);
  ASSERT_TRUE(a.ok() && b.ok());
  proto::NnWeights w = WeightsToProto(**a, TensorEncoding::kPackedFloat, 17);
  EXPECT_EQ(w.version(), 17u);
  EXPECT_EQ(w.tensors(0).name(), "conv1/weight");
  EXPECT_EQ(w.tensors(0).shape_size(), 4);
  proto::NnWeights parsed;
  ASSERT_TRUE(parsed.ParseFromString(w.SerializeAsString()));
  ASSERT_TRUE(WeightsFromProto(parsed, b->get()).ok());
  EXPECT_EQ(MatrixT<float>((*a)->flat_params()),
            MatrixT<float>((*b)->flat_params()));
}

TEST(WeightsIoTest, TruncatedFileIsDataLoss) {
  auto a = Network::Create(Small(), 1);
  ASSERT_TRUE(a.ok());
  const std::string path = TempPath("trunc.bin");
  ASSERT_TRUE(SaveWeights(path, **a).ok());
  const std::string bytes = ReadAll(path);
  for (size_t keep : {size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    WriteAll(path, bytes.substr(0, keep));
    Status s = LoadWeights(path, a->get());
    EXPECT_EQ(s.code(), StatusCode::kDataLoss) << keep << ": " << s;
    EXPECT_NE(s.message().find("truncated"), std::string::npos) << s;
  }
  std::remove(path.c_str());
}

TEST(WeightsIoTest, CorruptFileIsDataLossAndLeavesNetworkUnchanged) {
  auto a = Network::Create(Small(), 1);
  auto b = Network::Create(Small(), 2);
  ASSERT_TRUE(a.ok() && b.ok());
  const std::string path = TempPath("corrupt.bin");
  ASSERT_TRUE(SaveWeights(path, **a).ok());
  std::string bytes = ReadAll(path);
  bytes[bytes.size() / 2] ^= 0x40;  // one flipped bit in the float data
  WriteAll(path, bytes);
  const MatrixT<float> before = (*b)->flat_params();
  Status s = LoadWeights(path, b->get());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s;
  EXPECT_NE(s.message().find("corrupt"), std::string::npos) << s;
  EXPECT_EQ(MatrixT<float>((*b)->flat_params()), before);
  bytes[0] = 'Y';
  WriteAll(path, bytes);
  EXPECT_NE(LoadWeights(path, b->get()).message().find("bad magic"),
            std::string::npos);
  std::remove(path.c_str());
}

TEST(WeightsIoTest, MissingFileIsNotFound) {
  auto a = Network::Create(Small(), 1);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(LoadWeights(TempPath("nope.bin"), a->get()).code(),
            StatusCode::kNotFound);
}

TEST(WeightsIoTest, ArchitectureMismatchIsReported) {
  auto q = Network::Create(Small(HeadKind::kLinear), 1);
  auto p = Network::Create(Small(HeadKind::kSigmoid), 1);
  ASSERT_TRUE(q.ok() && p.ok());
  Status s = WeightsFromProto(WeightsToProto(**q), p->get());
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("architecture mismatch"), std::string::npos) << s;
}

TEST(WeightsIoTest, ShapeMismatchAndMissingOrExtraTensorsAreRejected) {
  auto a = Network::Create(Small(), 1);
  ASSERT_TRUE(a.ok());
  const proto::NnWeights good = WeightsToProto(**a);

  proto::NnWeights w = good;
  w.mutable_tensors(2)->set_shape(0, 6);  // conv2/weight {5,4,2,2} -> {6,..}
  Status s = WeightsFromProto(w, a->get());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("'conv2/weight' has shape [6,4,2,2], the "
                             "network expects [5,4,2,2]"),
            std::string::npos)
      << s;

  w = good;
  w.mutable_tensors(1)->mutable_data()->RemoveLast();
  s = WeightsFromProto(w, a->get());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s;

  w = good;
  w.mutable_tensors()->RemoveLast();
  EXPECT_NE(WeightsFromProto(w, a->get())
                .message()
                .find("missing tensor "
                      "'head/bias'"),
            std::string::npos);

  w = good;
  *w.add_tensors() = good.tensors(0);
  w.mutable_tensors(w.tensors_size() - 1)->set_name("extra");
  EXPECT_NE(WeightsFromProto(w, a->get()).message().find("unexpected"),
            std::string::npos);

  w = good;
  w.set_format_version(99);
  EXPECT_EQ(WeightsFromProto(w, a->get()).code(),
            StatusCode::kFailedPrecondition);
}

TEST(CheckpointIoTest, ResumedTrainingMatchesUninterruptedTraining) {
  const NetConfig c = Small();
  Fixture f(c);
  auto a = Network::Create(c, 1);
  auto b = Network::Create(c, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  Trainer ta(a->get(), TrainerConfig{});
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(ta.Step(f.batch(), nullptr).ok());

  const std::string path = TempPath("ckpt.bin");
  ASSERT_TRUE(SaveCheckpoint(path, **a, ta.adam()).ok());
  Trainer tb(b->get(), TrainerConfig{});
  ASSERT_TRUE(LoadCheckpoint(path, b->get(), &tb.adam()).ok());
  EXPECT_EQ(tb.adam().step(), 3);

  ASSERT_TRUE(ta.Step(f.batch(), nullptr).ok());
  ASSERT_TRUE(tb.Step(f.batch(), nullptr).ok());
  EXPECT_EQ(MatrixT<float>((*a)->flat_params()),
            MatrixT<float>((*b)->flat_params()));

  // A weights file is not a checkpoint.
  ASSERT_TRUE(SaveWeights(path, **a).ok());
  EXPECT_EQ(LoadCheckpoint(path, b->get(), &tb.adam()).code(),
            StatusCode::kDataLoss);
  std::remove(path.c_str());
}

TEST(CheckpointIoTest, CheckpointBeforeFirstStepHasZeroMoments) {
  auto a = Network::Create(Small(), 1);
  ASSERT_TRUE(a.ok());
  Adam adam(AdamConfig{});
  proto::NnCheckpoint c = CheckpointToProto(**a, adam);
  EXPECT_EQ(c.adam().step(), 0);
  EXPECT_EQ(c.adam().m_size(), static_cast<int>((*a)->params().size()));
  Adam restored(AdamConfig{});
  ASSERT_TRUE(CheckpointFromProto(c, a->get(), &restored).ok());
  EXPECT_EQ(restored.moments().at("fc1/weight").v[5], 0.0f);
}

TEST(FileTest, AtomicWriteReplacesAndLeavesNoTempFile) {
  const std::string path = TempPath("atomic.bin");
  ASSERT_TRUE(WriteFileAtomically(path, "first").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "second").ok());
  EXPECT_EQ(ReadAll(path), "second");
  EXPECT_FALSE(std::ifstream(path + ".tmp." + std::to_string(::getpid())));
  EXPECT_EQ(WriteFileAtomically("/nonexistent-dir/x", "y").code(),
            StatusCode::kUnavailable);
  std::remove(path.c_str());
}

TEST(FileTest, Crc32KnownValue) {
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);  // the CRC-32 check value
}

}  // namespace
}  // namespace xgdrl::nn
