// The small rules hostile input meets in core: nesting depth, memory budgets, escaped
// messages, ranges of options, and frame rates as the files state them.
#include <mtk/threads.hpp>

#include <cstdlib>
#include <mtk/detail/nesting.hpp>
#include <mtk/error.hpp>
#include <mtk/motion.hpp>
#include <mtk/options.hpp>

#include "test_support.hpp"

namespace mtk {
namespace {

TEST(Nesting, DepthIsMeasuredOutsideStringsAndRefusedPastTheLimit) {
  EXPECT_NO_THROW(check_bracket_nesting(std::string(1000, '[') + std::string(1000, ']'), "a.json"));
  Error e = test::error_of([] { check_bracket_nesting(std::string(1001, '['), "a.json"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_EQ(std::string(e.what()),
            "a.json: brackets nest deeper than 1000 levels (at byte 1000): no real file does, and parsers would run out of stack");
  // Brackets inside strings, escaped quotes included, are text.
  EXPECT_NO_THROW(check_bracket_nesting("{\"a\":\"" + std::string(5000, '[') + "\\\"" + std::string(5000, '{') + "\"}", "a.json", 10));
  EXPECT_NO_THROW(check_element_nesting("<a><b/><c><d></d></c></a><!-- <x><x><x> -->", "a.dae", 3));
  e = test::error_of([] { check_element_nesting("<a><b><c><d>", "a.dae", 3); });
  EXPECT_NE(e.message().find("XML elements nest deeper than 3"), std::string::npos);
}

TEST(MotionBudget, RefusesWhatAFileCannotJustifyAndSaysWhatItAsks) {
  EXPECT_EQ(motion_bytes(10, 2, 1), 10 * (2 * 32 + 24));
  EXPECT_EQ(motion_budget_bytes(0, 1000), 32e6 + 16000);
  EXPECT_EQ(motion_budget_bytes(100, 1000), 100e6);
  EXPECT_NO_THROW(check_motion_budget(1000, 31, 1, 32e6, "walk.bvh", "--opt max-memory=MB"));
  Error e = test::error_of([] { check_motion_budget(30000, 2000, 0, 34e6, "wide.bvh", "--opt max-memory=MB"); });
  EXPECT_EQ(std::string(e.what()),
            "wide.bvh: needs 30000 frames x 2000 joints (1920 MB), over the memory budget of 34 MB; raise it with --opt max-memory=MB");
}

TEST(Messages, ControlCharactersAreEscaped) {
  EXPECT_EQ(printable("a\x1b[31mb\n\t\x7f\xc3\xa9"), "a\\x1b[31mb\\n\\t\\x7f\xc3\xa9");
  Error e(ErrorCode::bad_input, "found '\x07'", SourceLocation{"x\ny.bvh", 3, 1});
  EXPECT_EQ(std::string(e.what()), "x\\ny.bvh:3:1: found '\\x07'");
}

TEST(Options, NumbersAreCheckedForRange) {
  OptionSpec fps{"fps", OptionType::number, "", "rate"};
  fps.minimum = 1e-3;
  fps.maximum = 1e5;
  OptionSpec count{"count", OptionType::integer, "1", "how many", {}, 0, 10};
  EXPECT_NO_THROW(Options::resolve({fps, count}, {{"fps", "120"}, {"count", "10"}}, "filter f"));
  for (const char* bad : {"0", "-1", "1e300", "inf", "nan", "100001"}) {
    Error e = test::error_of([&] { Options::resolve({fps}, {{"fps", bad}}, "filter f"); });
    EXPECT_EQ(e.code(), ErrorCode::usage) << bad;
  }
  Error e = test::error_of([&] { Options::resolve({count}, {{"count", "11"}}, "filter f"); });
  EXPECT_EQ(e.message(), "option 'count' of filter f must be from 0 to 10, got '11'");
}

TEST(FrameRate, TheRateAFrameTimeStatesAtItsWrittenPrecision) {
  EXPECT_EQ(decimals_written("0.03333"), 5);
  EXPECT_EQ(decimals_written(".0083333"), 7);
  EXPECT_EQ(decimals_written("8.3e-3"), 4);
  EXPECT_EQ(decimals_written("1"), 0);
  EXPECT_EQ(frame_rate_from_frame_time(0.03333, 5), 30.0);  // AnimatedDrawings' ".03333"
  EXPECT_EQ(frame_rate_from_frame_time(0.0333333, 7), 30.0);
  EXPECT_EQ(frame_rate_from_frame_time(0.0083333, 7), 120.0);
  EXPECT_EQ(frame_rate_from_frame_time(0.008333, 6), 120.0);
  EXPECT_EQ(frame_rate_from_frame_time(0.008342, 6), 1 / 0.008342);  // a real 119.875 fps capture
  EXPECT_EQ(frame_rate_from_frame_time(0.0334, 4), 30000.0 / 1001);  // what 29.97 fps rounds to
  EXPECT_EQ(frame_rate_from_frame_time(0.0345, 4), 29.0);            // 1/29 = 0.034483 is what 0.0345 says
  EXPECT_EQ(frame_rate_from_frame_time(0.034567, 6), 1 / 0.034567);
  EXPECT_EQ(frame_rate_from_frame_time(0.033367, 6), 30000.0 / 1001);  // NTSC
  EXPECT_EQ(frame_rate_from_frame_time(0.04, 2), 25.0);
  EXPECT_EQ(shortest_float_text(static_cast<float>(0.008342)), "0.008342");
}

}  // namespace
}  // namespace mtk

#include <mtk/detail/suggest.hpp>

namespace mtk {
namespace {

TEST(Suggest, ClosestNameWithinATypo) {
  const std::vector<std::string> names{"convert", "filter", "info", "plugins", "lowpass", "resample"};
  EXPECT_EQ(closest_name("convrt", names), "convert");
  EXPECT_EQ(closest_name("cnovert", names), "convert");  // neighbours swapped
  EXPECT_EQ(closest_name("lowpas", names), "lowpass");
  EXPECT_EQ(closest_name("inf", names), "info");
  EXPECT_EQ(closest_name("xyz", names), "");
  EXPECT_EQ(closest_name("convert", names), "") << "an exact name needs no suggestion";
}

// One thread policy: what a front end sets, else MTK_THREADS, else the cores.
TEST(Threads, BudgetIsWhatWasSetElseTheEnvironmentElseTheCores) {
  ::unsetenv("MTK_THREADS");
  const unsigned cores = thread_budget();
  EXPECT_GE(cores, 1u);
  ::setenv("MTK_THREADS", "3", 1);
  EXPECT_EQ(thread_budget(), 3u);
  set_thread_budget(2);
  EXPECT_EQ(thread_budget(), 2u) << "what the front end set wins";
  set_thread_budget(0);
  ::setenv("MTK_THREADS", "many", 1);
  EXPECT_EQ(thread_budget(), cores) << "a value that is no count is ignored";
  ::unsetenv("MTK_THREADS");
  EXPECT_EQ(thread_budget(), cores);
}

}  // namespace
}  // namespace mtk
