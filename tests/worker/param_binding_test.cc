#include "common/algorithms/param_binding.h"

#include <gtest/gtest.h>

namespace mcsweep {
namespace {

enum class Mode { kFast, kSlow };
struct Inner {
  int64_t every = 5;
};
struct Config {
  double rate = 0.25;
  int size = 8;
  int64_t budget = 1000;
  bool flag = true;
  Mode mode = Mode::kSlow;
  std::vector<int> layers = {3, 4};
  Inner inner;
};

ParamBinding<Config> Binding() {
  ParamBinding<Inner> inner;
  inner.Int("every", &Inner::every, 0, 100, "inner");
  ParamBinding<Config> b;
  b.Real("rate", &Config::rate, Interval::OpenClosed(0, 1), "a rate")
      .Int("size", &Config::size, 1, 64, "a size")
      .Int("budget", &Config::budget, 1, 1000000, "a budget")
      .Bool("flag", &Config::flag, "a flag")
      .Choice("mode", &Config::mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}}, "a mode")
      .IntList("layers", &Config::layers, 1, 512, "layers")
      .Include(&Config::inner, inner)
      .Declare(IntParam("episodes", 10, 1, 100, "read elsewhere"));
  return b;
}

TEST(ParamBindingTest, DeclaresEachFieldOnceWithTheConfigsOwnDefaults) {
  const ParamBinding<Config> b = Binding();
  std::vector<std::string> names;
  for (const ParamSpec& s : b.specs()) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"rate", "size", "budget", "flag", "mode", "layers",
                                             "every", "episodes"}));
  EXPECT_EQ(std::get<double>(b.specs()[0].default_value), 0.25);
  EXPECT_EQ(b.specs()[0].Allowed(), "a real number in (0, 1]");
  EXPECT_EQ(std::get<int64_t>(b.specs()[1].default_value), 8);
  EXPECT_EQ(std::get<std::string>(b.specs()[4].default_value), "slow");
  EXPECT_EQ(std::get<std::vector<int64_t>>(b.specs()[5].default_value),
            (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(std::get<int64_t>(b.specs()[6].default_value), 5);
}

TEST(ParamBindingTest, ReadsEveryFieldBackFromAResolvedSet) {
  const ParamBinding<Config> b = Binding();
  auto params = ResolveParams("t", b.specs(),
                              {{"rate", 0.5},
                               {"size", int64_t{16}},
                               {"budget", int64_t{7}},
                               {"flag", false},
                               {"mode", std::string("fast")},
                               {"layers", std::vector<int64_t>{9}},
                               {"every", int64_t{0}}});
  ASSERT_TRUE(params.ok()) << params.status().message();
  const Config c = b.Read(*params);
  EXPECT_EQ(c.rate, 0.5);
  EXPECT_EQ(c.size, 16);
  EXPECT_EQ(c.budget, 7);
  EXPECT_FALSE(c.flag);
  EXPECT_EQ(c.mode, Mode::kFast);
  EXPECT_EQ(c.layers, std::vector<int>{9});
  EXPECT_EQ(c.inner.every, 0);
}

TEST(ParamBindingTest, DefaultsReadBackAsTheDefaultConfig) {
  const ParamBinding<Config> b = Binding();
  const Config c = b.Read(*ResolveParams("t", b.specs(), {}));
  const Config d;
  EXPECT_EQ(c.rate, d.rate);
  EXPECT_EQ(c.mode, d.mode);
  EXPECT_EQ(c.layers, d.layers);
  EXPECT_EQ(c.inner.every, d.inner.every);
}

}  // namespace
}  // namespace mcsweep
