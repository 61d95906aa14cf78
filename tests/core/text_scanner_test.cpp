#include <mtk/detail/text_scanner.hpp>

#include <gtest/gtest.h>

#include <charconv>
#include <random>

namespace mtk {
namespace {

std::string error_text(const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(TextScanner, LocationsAreLineAndColumn) {
  TextScanner in("HIERARCHY\r\nROOT hip\n  OFFSET 1 x 3\n", "walk.bvh");
  in.expect_word("HIERARCHY");
  in.expect_word("ROOT");
  in.word();
  in.expect_word("OFFSET");
  in.number_in_line("OFFSET value");
  EXPECT_EQ(error_text([&] { in.number_in_line("OFFSET value"); }), "walk.bvh:3:12: expected OFFSET value (a number), found 'x'");
}

TEST(TextScanner, ExpectWordSaysWhatItFound) {
  TextScanner in("\n\n   OFSET 1\n", "walk.bvh");
  EXPECT_EQ(error_text([&] { in.expect_word("OFFSET"); }), "walk.bvh:3:4: expected OFFSET, found 'OFSET'");
}

TEST(TextScanner, NumbersMustBeFiniteAndWhole) {
  for (const char* bad : {"nan", "inf", "-inf", "1.5.2", "1e999", "12abc", "--1"}) {
    TextScanner in(bad, "f");
    EXPECT_NE(error_text([&] { in.number_in_line("value"); }), "no error") << bad;
  }
}

TEST(TextScanner, FastDecimalPathEqualsFromChars) {
  // The hand-written fast path must give the very same double as std::from_chars.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> value(-1000, 1000);
  std::uniform_int_distribution<int> decimals(0, 9), exponent(-30, 30), style(0, 3);
  for (int i = 0; i < 100000; ++i) {
    char text[64];
    int n;
    switch (style(rng)) {
      case 0:
        n = std::snprintf(text, sizeof text, "%.*f", decimals(rng), value(rng));
        break;
      case 1:
        n = std::snprintf(text, sizeof text, "%.*e", decimals(rng), value(rng) * std::pow(10.0, exponent(rng)));
        break;
      case 2:
        n = std::snprintf(text, sizeof text, "%.17g", value(rng));
        break;
      default:
        n = std::snprintf(text, sizeof text, "%.6g", value(rng) * std::pow(10.0, exponent(rng)));
        break;
    }
    std::string s(text, static_cast<std::size_t>(n));
    double expected;
    std::from_chars(s.data(), s.data() + s.size(), expected);
    TextScanner in(s, "f");
    double got = in.number_in_line("value");
    ASSERT_EQ(got, expected) << s;
  }
}

TEST(TextScanner, LeadingPlusAndBareDecimalPoint) {
  TextScanner in("+1.5 .0083333 -0.5", "f");
  EXPECT_EQ(in.number_in_line("a"), 1.5);
  EXPECT_EQ(in.number_in_line("b"), 0.0083333);
  EXPECT_EQ(in.number_in_line("c"), -0.5);
}

TEST(TextScanner, ChunkStartsAtItsLine) {
  TextScanner in("1 2\nbad\n", "m.bvh", 40);
  in.next_line();
  EXPECT_EQ(error_text([&] { in.number_in_line("channel value"); }), "m.bvh:41:1: expected channel value (a number), found 'bad'");
}

}  // namespace
}  // namespace mtk
