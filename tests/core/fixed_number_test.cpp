// The text exporters' fixed-decimal numbers: the characters std::to_chars(fixed) writes,
// for every count of decimals the exporters allow, on angles, tiny and large values, and
// values that sit exactly on a half, where the shortcut must hand over to to_chars; both
// fixed_number and the NumberText the exporters write with.
#include <mtk/detail/fixed_number.hpp>

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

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
  detail::NumberText text;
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
      const std::string expected = reference(v, decimals);
      ASSERT_EQ(std::string(detail::fixed_number(v, decimals, buffer)), expected) << v << " with " << decimals << " decimals";
      // NumberText, through write_fixed<decimals> up to 9.
      text.clear();
      text.put('[');
      text.number(v, decimals);
      text.put(']');
      ASSERT_EQ(std::string(text.view()), "[" + expected + "]") << v << " with " << decimals << " decimals";
      // And the exporters' rows (write_fixed_row), here a row of one.
      text.clear();
      text.numbers(&v, 1, decimals, ' ');
      ASSERT_EQ(std::string(text.view()), expected) << v << " with " << decimals << " decimals, as a row";
    }
}

TEST(FixedNumber, NegativeZeroAndLargeValues) {
  char buffer[64];
  EXPECT_EQ(detail::fixed_number(-0.0, 6, buffer), "0.000000");
  EXPECT_EQ(detail::fixed_number(-1e-9, 6, buffer), "0.000000");
  EXPECT_EQ(detail::fixed_number(-1.5e-6, 6, buffer), "-0.000002");
  EXPECT_EQ(detail::fixed_number(123456789012.25, 2, buffer), "123456789012.25");  // past the shortcut's range
  EXPECT_EQ(detail::fixed_number(0.125, 2, buffer), reference(0.125, 2));          // an exact half
  detail::NumberText text;
  for (double v : {-0.0, -1e-9, -1.5e-6, 123456789012.25, 0.125, 999.9999996, 1000.0, -5.5}) {
    text.clear();
    text.number(v, 6);
    EXPECT_EQ(std::string(text.view()), reference(v, 6)) << v;
  }
}

// Whole rows (write_fixed_row, eight numbers at once where the CPU has AVX-512): the same
// characters as to_chars value by value, for every row length around the 8 lanes, every
// precision, and the values each lane must hand over (halves, 999.9999996 rounding to four
// integer digits, signs that vanish, large, infinite and NaN).
TEST(FixedNumber, RowsWriteWhatToCharsWritesValueByValue) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-720, 720), unit(-1, 1);
  std::uniform_int_distribution<int> exponent(-30, 12), pick(0, 9);
  detail::NumberText text;
  for (int decimals = 0; decimals <= 12; ++decimals)
    for (std::size_t length = 1; length <= 27; ++length)
      for (int round = 0; round < 40; ++round) {
        std::vector<double> row(length);
        for (double& v : row) {
          const double half = (std::round(angle(rng) * 1000) + 0.5) / std::pow(10.0, std::min(decimals, 9));
          switch (pick(rng)) {
            case 0:
              v = std::ldexp(unit(rng), exponent(rng));
              break;
            case 1:
              v = half;
              break;
            case 2:
              v = std::nextafter(half, round % 2 ? 0.0 : 1e9);
              break;
            case 3:
              v = (round % 2 ? -1 : 1) * (1000 - 0.4 / std::pow(10.0, std::min(decimals, 9)));
              break;
            case 4:
              v = -0.4 / std::pow(10.0, std::min(decimals, 9));  // prints as zero, without its sign
              break;
            case 5:
              v = round % 3 == 0 ? std::numeric_limits<double>::infinity() : round % 3 == 1 ? -1e15 : std::nan("");
              break;
            default:
              v = angle(rng);
          }
        }
        std::string expected;
        for (std::size_t i = 0; i < length; ++i) {
          if (i) expected += ' ';
          expected += reference(row[i], decimals);
        }
        text.clear();
        text.numbers(row.data(), row.size(), decimals, ' ');
        ASSERT_EQ(std::string(text.view()), expected) << "row of " << length << " with " << decimals << " decimals";
      }
}

}  // namespace
}  // namespace mtk
