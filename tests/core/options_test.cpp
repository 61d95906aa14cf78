#include <mtk/error.hpp>
#include <mtk/options.hpp>

#include <gtest/gtest.h>

namespace mtk {
namespace {

const std::vector<OptionSpec> specs = {
    {"precision", OptionType::integer, "6", "decimals"},
    {"order", OptionType::choice, "source", "rotation order", {"source", "XYZ"}},
    {"scale", OptionType::number, "", "scale factor"},
    {"mesh", OptionType::boolean, "true", "write a mesh"},
};

TEST(Options, DefaultsAreFilledAndAbsentOptionalsStayAbsent) {
  Options o = Options::resolve(specs, {}, "exporter x");
  EXPECT_EQ(o.get_int("precision"), 6);
  EXPECT_EQ(o.get("order"), "source");
  EXPECT_TRUE(o.get_bool("mesh"));
  EXPECT_FALSE(o.has("scale"));
}

TEST(Options, GivenValuesAreChecked) {
  Options o = Options::resolve(specs, {{"precision", "3"}, {"scale", "2.5"}, {"mesh", "no"}}, "exporter x");
  EXPECT_EQ(o.get_int("precision"), 3);
  EXPECT_DOUBLE_EQ(o.get_number("scale"), 2.5);
  EXPECT_FALSE(o.get_bool("mesh"));
}

TEST(Options, UnknownKeyListsTheKnownOnes) {
  Error e = [] {
    try {
      Options::resolve(specs, {{"precison", "3"}}, "exporter bvh");
    } catch (const Error& e) {
      return e;
    }
    return Error(ErrorCode::internal, "none");
  }();
  EXPECT_EQ(e.code(), ErrorCode::usage);
  EXPECT_EQ(e.message(), "unknown option 'precison' for exporter bvh (known: precision, order, scale, mesh)");
}

TEST(Options, WrongTypesAreUsageErrors) {
  for (auto [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"precision", "six"}, {"precision", "6.5"}, {"scale", "nan"}, {"mesh", "maybe"}, {"order", "QRS"}}) {
    try {
      Options::resolve(specs, {{key, value}}, "exporter bvh");
      ADD_FAILURE() << key << "=" << value << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::usage);
      EXPECT_NE(e.message().find("'" + key + "'"), std::string::npos) << e.message();
    }
  }
}

TEST(Options, AssignmentNeedsAnEqualsSign) {
  std::map<std::string, std::string> v;
  parse_option_assignment("precision=3", v);
  EXPECT_EQ(v["precision"], "3");
  EXPECT_THROW(parse_option_assignment("precision", v), Error);
  EXPECT_THROW(parse_option_assignment("=3", v), Error);
}

}  // namespace
}  // namespace mtk
