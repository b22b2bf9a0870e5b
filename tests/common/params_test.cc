#include "common/params.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

std::vector<ParamSpec> Specs() {
  return {
      DoubleParam("alpha", 0.5, Interval::OpenClosed(0, 1), "learning rate"),
      IntParam("bins", 25, 2, 1000, "bins"),
      BoolParam("double_dqn", false, "double"),
      ChoiceParam("policy", "epsilon_greedy", {"epsilon_greedy", "greedy", "random"}, "p"),
      IntListParam("hidden", {24, 48}, 1, 4096, "layers"),
  };
}

std::string ParseError(const std::string& name, const std::string& text) {
  const auto specs = Specs();
  auto v = ParseParamValue(*FindParamSpec(specs, name), text);
  EXPECT_FALSE(v.ok()) << name << "=" << text;
  return v.ok() ? "" : v.status().message();
}

// Copies share their values until one changes (a sweep's seeds hold one map): a change to a
// copy is its own, and the others keep theirs and their text.
TEST(ParamsTest, ACopyIsItsOwnOnceChanged) {
  const auto specs = Specs();
  auto set = ResolveParams("t", specs, {{"alpha", 0.25}});
  ASSERT_TRUE(set.ok());
  const ParamSet a = *set;
  ParamSet b = a;
  EXPECT_TRUE(b.SharesValuesWith(a));
  EXPECT_EQ(b.ToJson(), a.ToJson());
  b.Set("alpha", 0.75);
  EXPECT_FALSE(b.SharesValuesWith(a));
  EXPECT_EQ(a.Double("alpha"), 0.25);
  EXPECT_EQ(b.Double("alpha"), 0.75);
  ParamSet c = a;
  c.Erase("bins");
  EXPECT_TRUE(a.Has("bins"));
  EXPECT_FALSE(c.Has("bins"));
  EXPECT_FALSE(ParamSet().SharesValuesWith(ParamSet()));
  EXPECT_TRUE(ParamSet().values().empty());
}

// ParamFields keeps the last text's fields (a sweep's seeds share one text): texts read in turn,
// again and malformed, each give their own.
TEST(ParamsTest, FieldsOfTextsReadInTurnAreEachTheirOwn) {
  const std::string a = R"({"alpha":0.5,"policy":"greedy"})", b = R"({"alpha":0.25})";
  using Fields = std::vector<std::pair<std::string, std::string>>;
  for (int round = 0; round < 2; ++round) {
    EXPECT_EQ(ParamFields(a), (Fields{{"alpha", "0.5"}, {"policy", "greedy"}}));
    EXPECT_EQ(ParamFields(a), (Fields{{"alpha", "0.5"}, {"policy", "greedy"}}));
    EXPECT_EQ(ParamText(a, "policy"), "greedy");
    EXPECT_EQ(ParamFields(b), (Fields{{"alpha", "0.25"}}));
    EXPECT_EQ(ParamText(b, "policy"), "");
    EXPECT_TRUE(ParamFields("not json").empty());
    EXPECT_TRUE(ParamFields("").empty());
  }
}

TEST(ParamsTest, ParsesEachType) {
  const auto specs = Specs();
  EXPECT_EQ(std::get<double>(*ParseParamValue(specs[0], "0.25")), 0.25);
  EXPECT_EQ(std::get<double>(*ParseParamValue(specs[0], "1")), 1.0);
  EXPECT_EQ(std::get<int64_t>(*ParseParamValue(specs[1], "40")), 40);
  EXPECT_EQ(std::get<bool>(*ParseParamValue(specs[2], "true")), true);
  EXPECT_EQ(std::get<std::string>(*ParseParamValue(specs[3], "greedy")), "greedy");
  EXPECT_EQ(std::get<std::vector<int64_t>>(*ParseParamValue(specs[4], "[64, 64]")),
            (std::vector<int64_t>{64, 64}));
  EXPECT_EQ(std::get<std::vector<int64_t>>(*ParseParamValue(specs[4], "32,16,8")),
            (std::vector<int64_t>{32, 16, 8}));
}

TEST(ParamsTest, OpenLowerBoundRejectsTheBoundItself) {
  EXPECT_EQ(ParseError("alpha", "0"), "expected a real number in (0, 1], got 0");
  EXPECT_EQ(ParseError("alpha", "1.5"), "expected a real number in (0, 1], got 1.5");
}

TEST(ParamsTest, WrongTypesSayWhatIsAllowedAndWhatCame) {
  EXPECT_EQ(ParseError("alpha", "fast"), "expected a real number in (0, 1], got 'fast'");
  EXPECT_EQ(ParseError("bins", "2.5"), "expected an integer in [2, 1000], got '2.5'");
  EXPECT_EQ(ParseError("bins", "1"), "expected an integer in [2, 1000], got 1");
  EXPECT_EQ(ParseError("policy", "softmax"),
            "expected one of epsilon_greedy, greedy, random, got 'softmax'");
  EXPECT_EQ(ParseError("double_dqn", "maybe"), "expected true or false, got 'maybe'");
  EXPECT_EQ(ParseError("hidden", "[]"),
            "expected a list of integers, each [1, 4096], got an empty list");
  EXPECT_NE(ParseError("hidden", "[24, 0]").find("got [24, 0]"), std::string::npos);
  EXPECT_NE(ParseError("alpha", "nan").find("got 'nan'"), std::string::npos);
}

TEST(ParamsTest, ResolveAppliesOverridesOverDefaults) {
  auto set = ResolveParams("t", Specs(), {{"alpha", 0.25}, {"bins", int64_t{40}}});
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->Double("alpha"), 0.25);
  EXPECT_EQ(set->Int("bins"), 40);
  EXPECT_EQ(set->Choice("policy"), "epsilon_greedy");
}

TEST(ParamsTest, ResolveConvertsIntegersForRealParameters) {
  auto set = ResolveParams("t", Specs(), {{"alpha", int64_t{1}}});
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(set->Double("alpha"), 1.0);
}

TEST(ParamsTest, ResolveRejectsUnknownKeysListingTheKnownOnes) {
  auto set = ResolveParams("qlearning", Specs(), {{"alhpa", 0.1}});
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.status().message(),
            "unknown parameter 'alhpa' for qlearning; known: alpha, bins, double_dqn, policy, "
            "hidden");
}

TEST(ParamsTest, ResolveRejectsAValueOfTheWrongType) {
  auto set = ResolveParams("t", Specs(), {{"bins", 2.5}});
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.status().message(),
            "parameter 'bins': expected an integer in [2, 1000], got a real number");
}

TEST(ParamsTest, JsonIsSortedAndTyped) {
  auto set = ResolveParams("t", Specs(), {{"alpha", 1.0}});
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(set->ToJson(),
            "{\"alpha\":1.0,\"bins\":25,\"double_dqn\":false,\"hidden\":[24,48],"
            "\"policy\":\"epsilon_greedy\"}");
}

TEST(ParamsTest, SplitAssignment) {
  auto kv = SplitAssignment(" alpha = 0.3 ");
  ASSERT_TRUE(kv.ok());
  EXPECT_EQ(kv->first, "alpha");
  EXPECT_EQ(kv->second, "0.3");
  EXPECT_FALSE(SplitAssignment("alpha").ok());
  EXPECT_FALSE(SplitAssignment("=3").ok());
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

TEST(ParamsJsonTest, ReadsBackWhatToJsonWrites) {
  auto set = ResolveParams("t", Specs(),
                           {{"alpha", 0.1 + 0.2},
                            {"hidden", std::vector<int64_t>{7}},
                            {"policy", std::string("greedy")},
                            {"double_dqn", true}});
  ASSERT_TRUE(set.ok());
  auto back = ParamSetFromJson("t", Specs(), set->ToJson());
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->ToJson(), set->ToJson());
  EXPECT_EQ(back->Double("alpha"), 0.1 + 0.2);  // bit for bit
  EXPECT_EQ(back->IntList("hidden"), (std::vector<int64_t>{7}));
}

TEST(ParamsJsonTest, RejectsMalformedAndOutOfRange) {
  EXPECT_FALSE(ParamSetFromJson("t", Specs(), "{\"alpha\":").ok());
  EXPECT_FALSE(ParamSetFromJson("t", Specs(), "{\"alpha\":0.5} x").ok());
  EXPECT_FALSE(ParamSetFromJson("t", Specs(), "[1]").ok());
  auto range = ParamSetFromJson("t", Specs(), "{\"alpha\":2.0}");
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.status().message().find("parameter 'alpha'"), std::string::npos);
  EXPECT_FALSE(ParamSetFromJson("t", Specs(), "{\"nope\":1}").ok());
  auto defaults = ParamSetFromJson("t", Specs(), "{}");
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->Int("bins"), 25);
}

}  // namespace
}  // namespace mcsweep
