#include "rover/core/number_text.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

namespace rover {
namespace {

double ReadBack(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  EXPECT_EQ(*end, '\0') << text;
  return v;
}

TEST(NumberTextTest, ShortestTextIsTheShortestExactText) {
  EXPECT_EQ(ShortestText(0.2), "0.2");
  EXPECT_EQ(ShortestText(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(ShortestText(1e-7), "1e-07");
  EXPECT_EQ(ShortestText(-2.5), "-2.5");
  EXPECT_EQ(ShortestText(40.0), "40");
  EXPECT_EQ(ShortestText(-0.0), "0");
  EXPECT_EQ(ShortestText(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(ShortestText(std::numeric_limits<double>::quiet_NaN()), "nan");
}

TEST(NumberTextTest, ReadableTextIsPositionalInTheUsualRange) {
  EXPECT_EQ(ReadableText(4e7), "40000000");
  EXPECT_EQ(ReadableText(1e-5), "0.00001");
  EXPECT_EQ(ReadableText(0.2), "0.2");
  EXPECT_EQ(ReadableText(-0.0), "0");
  EXPECT_EQ(ReadableText(1e15), "1e+15");
  EXPECT_EQ(ReadableText(9e-6), "9e-06");
  EXPECT_EQ(ReadableText(-std::numeric_limits<double>::max()), "-1.7976931348623157e+308");
}

// Every finite double, from random bit patterns (all exponents), reads back bit for bit.
TEST(NumberTextTest, BothReadBackExactly) {
  std::mt19937_64 rng(17);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isfinite(v)) continue;
    ++checked;
    const double want = v == 0 ? 0.0 : v;
    ASSERT_EQ(std::bit_cast<uint64_t>(ReadBack(ShortestText(v))), std::bit_cast<uint64_t>(want))
        << ShortestText(v);
    ASSERT_EQ(std::bit_cast<uint64_t>(ReadBack(ReadableText(v))), std::bit_cast<uint64_t>(want))
        << ReadableText(v);
  }
  EXPECT_GT(checked, 19000);
}

}  // namespace
}  // namespace rover
