// The text exporters' fixed-decimal numbers: the characters std::to_chars(fixed) writes,
// for every count of decimals the exporters allow, on angles, tiny and large values, and
// values that sit exactly on a half, where the shortcut must hand over to to_chars.
#include <mtk/detail/fixed_number.hpp>

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <random>

namespace mtk {
namespace {

std::string reference(double v, int decimals) {
  char buffer[400];
  auto [p, ec] = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::fixed, decimals);
  std::string text(buffer, p);
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

TEST(FixedNumber, WritesWhatToCharsWritesForEveryPrecision) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-720, 720), unit(-1, 1);
  std::uniform_int_distribution<int> exponent(-40, 40);
  for (int decimals = 0; decimals <= 17; ++decimals)
    for (int i = 0; i < 20000; ++i) {
      double v = 0;
      switch (i % 4) {
        case 0:
          v = angle(rng);
          break;
        case 1:
          v = std::ldexp(unit(rng), exponent(rng));
          break;
        // Exact halves at this precision, and their neighbours.
        case 2:
          v = (std::round(angle(rng) * 1000) + 0.5) / std::pow(10.0, std::min(decimals, 9));
          break;
        default:
          v = std::nextafter((std::round(angle(rng)) + 0.5) / std::pow(10.0, std::min(decimals, 9)), i % 8 < 4 ? 0.0 : 1e9);
      }
      char buffer[64];
      ASSERT_EQ(std::string(detail::fixed_number(v, decimals, buffer)), reference(v, decimals)) << v << " with " << decimals << " decimals";
    }
}

TEST(FixedNumber, NegativeZeroAndLargeValues) {
  char buffer[64];
  EXPECT_EQ(detail::fixed_number(-0.0, 6, buffer), "0.000000");
  EXPECT_EQ(detail::fixed_number(-1e-9, 6, buffer), "0.000000");
  EXPECT_EQ(detail::fixed_number(-1.5e-6, 6, buffer), "-0.000002");
  EXPECT_EQ(detail::fixed_number(123456789012.25, 2, buffer), "123456789012.25");  // past the shortcut's range
  EXPECT_EQ(detail::fixed_number(0.125, 2, buffer), reference(0.125, 2));          // an exact half
}

}  // namespace
}  // namespace mtk
