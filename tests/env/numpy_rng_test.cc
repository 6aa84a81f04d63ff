#include "env/numpy_rng.h"

#include <gtest/gtest.h>

namespace xgdrl::env {
namespace {

// Reference values printed by numpy 1.24 (Debian 12 python3-numpy):
//   np.random.SeedSequence(s).pool, .generate_state(4, np.uint64),
//   np.random.PCG64(s).random_raw(), np.random.default_rng(s).uniform().
TEST(SeedSequenceTest, PoolMatchesNumpy) {
  EXPECT_EQ(SeedSequence(0).pool(),
            (std::array<uint32_t, 4>{0xfe40eb07, 0x4f363a36, 0x4eb2009d,
                                     0xc89a7aa7}));
  EXPECT_EQ(SeedSequence(4294967301ULL).pool(),
            (std::array<uint32_t, 4>{0x73d34ef0, 0xda919992, 0x5c469880,
                                     0x2789f14b}));
  EXPECT_EQ(SeedSequence(18446744073709551615ULL).pool(),
            (std::array<uint32_t, 4>{0xfaf3ecf4, 0xfa0f8930, 0xe9f89a67,
                                     0x0e23d1f9}));
}

TEST(SeedSequenceTest, GenerateStateMatchesNumpy) {
  EXPECT_EQ(
      SeedSequence(0).GenerateState64(4),
      (std::vector<uint64_t>{15793235383387715774ULL, 12390638538380655177ULL,
                             2361836109651742017ULL, 3188717715514472916ULL}));
}

TEST(Pcg64Test, RawOutputMatchesNumpy) {
  Pcg64 bits{SeedSequence(0)};
  EXPECT_EQ(bits.NextUint64(), 0xa30febcfd9c2825fULL);
  EXPECT_EQ(bits.NextUint64(), 0x4510bdf882d9d721ULL);
  EXPECT_EQ(bits.NextUint64(), 0x0a7d3da94ecde8b8ULL);
  EXPECT_EQ(Pcg64{SeedSequence(1)}.NextUint64(), 0x8306bdf37922e4ffULL);
  EXPECT_EQ(Pcg64{SeedSequence(42)}.NextUint64(), 0xc621fbcd16d92688ULL);
}

TEST(NumpyGeneratorTest, UniformMatchesNumpyBitwise) {
  NumpyGenerator g0(0);
  EXPECT_EQ(g0.Uniform(0, 1), 0.6369616873214543);
  EXPECT_EQ(g0.Uniform(0, 1), 0.2697867137638703);
  NumpyGenerator g42(42);
  EXPECT_EQ(g42.Uniform(0, 1), 0.7739560485559633);
  EXPECT_EQ(g42.Uniform(0, 1), 0.4388784397520523);
  NumpyGenerator gmax(18446744073709551615ULL);
  EXPECT_EQ(gmax.Uniform(0, 1), 0.6800266789616931);
}

}  // namespace
}  // namespace xgdrl::env
