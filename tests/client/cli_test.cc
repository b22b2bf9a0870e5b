// End-to-end tests of `mcsweep train` and `mcsweep rollout`: the real binary, real arguments.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cctype>
#include <filesystem>
#include <fstream>

#include "common/text.h"
#include "tests/testutil.h"

namespace mcsweep {
namespace {

using test::Lines;
using test::RunMcsweep;

TEST(TrainCommandTest, WritesTheCsvColumnsInOrderOneRowPerEpisode) {
  const auto r = RunMcsweep({"train", "--algo", "qlearning", "--episodes", "30", "--seed", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 31u);
  EXPECT_EQ(lines[0], "episode,total_reward,steps,reached_goal,epsilon,seconds,eval_reward");
  const auto first = Split(lines[1], ',');
  ASSERT_EQ(first.size(), 7u);
  EXPECT_EQ(first[0], "0");
  EXPECT_EQ(first[1], "-" + first[2]);  // -1 per step
  EXPECT_EQ(first[4], "0.5");
  EXPECT_EQ(first[6], "");
  EXPECT_EQ(Split(lines[30], ',')[0], "29");
  // The summary line goes to stderr.
  EXPECT_NE(r.err.find("qlearning: 30 episodes"), std::string::npos) << r.err;
}

// Every column but the wall time, so two runs can be compared.
std::string WithoutSeconds(const std::string& csv) {
  std::string out;
  for (const auto& line : Lines(csv)) {
    auto f = Split(line, ',');
    f.erase(f.begin() + 5);
    for (size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += "\n";
  }
  return out;
}

TEST(TrainCommandTest, SameSeedGivesTheSameCsvAndOutWritesAFile) {
  test::TempDir dir;
  const std::string path = (dir.path() / "run.csv").string();
  const auto a = RunMcsweep({"train", "--algo", "qlearning", "--episodes", "40", "--seed", "9",
                             "--set", "alpha=0.25", "--out", path});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, "");
  const auto b = RunMcsweep(
      {"train", "--algo", "qlearning", "--episodes", "40", "--seed", "9", "--set", "alpha=0.25"});
  const auto c = RunMcsweep(
      {"train", "--algo", "qlearning", "--episodes", "40", "--seed", "10", "--set", "alpha=0.25"});
  EXPECT_EQ(WithoutSeconds(test::ReadFile(path)), WithoutSeconds(b.out));
  EXPECT_NE(WithoutSeconds(b.out), WithoutSeconds(c.out));
}

// MCSWEEP_KERNELS picks a narrower instruction set for the products; the numbers stay the same
// bit for bit (on a CPU with only SSE2 both runs use it). A name the CPU cannot run, or no
// instruction set at all, is said on stderr and the widest is used.
TEST(TrainCommandTest, EveryKernelInstructionSetGivesTheSameCsv) {
  for (const std::string algo : {"dqn", "a2c"}) {
    const std::vector<std::string> args = {
        MCSWEEP_BINARY, "train", "--algo", algo,           "--episodes", "3",
        "--seed",       "4",     "--set",  "max_steps=300"};
    auto with = [&](const std::string& kernels) {
      std::vector<std::string> env_args = {"MCSWEEP_KERNELS=" + kernels};
      env_args.insert(env_args.end(), args.begin(), args.end());
      return test::RunCommand("/usr/bin/env", env_args);
    };
    const auto widest = with("");
    const auto sse2 = with("sse2");
    const auto bogus = with("neon");
    ASSERT_EQ(widest.exit_code, 0) << widest.err;
    ASSERT_EQ(sse2.exit_code, 0) << sse2.err;
    ASSERT_EQ(bogus.exit_code, 0) << bogus.err;
    EXPECT_EQ(test::Lines(widest.out).size(), 4u) << algo;
    EXPECT_EQ(WithoutSeconds(sse2.out), WithoutSeconds(widest.out)) << algo;
    EXPECT_EQ(WithoutSeconds(bogus.out), WithoutSeconds(widest.out)) << algo;
    EXPECT_NE(bogus.err.find("MCSWEEP_KERNELS=neon: expected sse2, avx2 or avx512"),
              std::string::npos)
        << bogus.err;
    EXPECT_EQ(sse2.err.find("MCSWEEP_KERNELS"), std::string::npos) << sse2.err;
  }
}

TEST(TrainCommandTest, MaxStepsCapsEveryEpisode) {
  const auto r = RunMcsweep(
      {"train", "--algo", "qlearning", "--episodes", "5", "--max-steps", "100", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  for (size_t i = 1; i < lines.size(); ++i) {
    EXPECT_EQ(Split(lines[i], ',')[2], "100");
    EXPECT_EQ(Split(lines[i], ',')[3], "0");
  }
  EXPECT_EQ(r.err, "");
}

struct BadInput {
  std::vector<std::string> args;
  std::string message;
};

void PrintTo(const BadInput& b, std::ostream* os) {
  for (const auto& a : b.args) *os << a << ' ';
}

// A readable test name from the arguments ("algo_qlearning_set_alpha_0").
std::string CaseName(const ::testing::TestParamInfo<BadInput>& info) {
  std::string name;
  for (const auto& a : info.param.args) {
    for (const char c : a) {
      if (std::isalnum(static_cast<unsigned char>(c))) {
        name += c;
      } else if (!name.empty() && name.back() != '_') {
        name += '_';
      }
    }
    if (!name.empty() && name.back() != '_') name += '_';
  }
  return "c" + std::to_string(info.index) + "_" + name;
}

class TrainBadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(TrainBadInputTest, ExitsTwoNamingTheParameter) {
  const auto& p = GetParam();
  std::vector<std::string> args = {"train"};
  args.insert(args.end(), p.args.begin(), p.args.end());
  const auto r = RunMcsweep(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(p.message), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

INSTANTIATE_TEST_SUITE_P(
    All, TrainBadInputTest,
    ::testing::Values(
        BadInput{{"--algo", "sarsa"}, "unknown algorithm 'sarsa'; expected one of qlearning"},
        BadInput{{"--algo", "qlearning", "--set", "alhpa=0.1"}, "unknown parameter 'alhpa'"},
        BadInput{{"--algo", "qlearning", "--set", "alpha=0"},
                 "parameter 'alpha': expected a real number in (0, 1], got 0"},
        BadInput{{"--algo", "qlearning", "--set", "alpha=1.01"}, "got 1.01"},
        BadInput{{"--algo", "qlearning", "--set", "gamma=-0.1"},
                 "parameter 'gamma': expected a real number in [0, 1], got -0.1"},
        BadInput{{"--algo", "qlearning", "--set", "epsilon=2"},
                 "parameter 'epsilon': expected a real number in [0, 1], got 2"},
        BadInput{{"--algo", "qlearning", "--set", "bins=1"},
                 "parameter 'bins': expected an integer in [2, 1000], got 1"},
        BadInput{{"--algo", "qlearning", "--set", "bins=ten"}, "got 'ten'"},
        BadInput{{"--algo", "qlearning", "--episodes", "0"},
                 "parameter 'episodes': expected an integer in [1, 100000000], got 0"},
        BadInput{{"--algo", "qlearning", "--set", "policy=softmax"},
                 "expected one of epsilon_greedy, greedy, random, got 'softmax'"},
        BadInput{{"--algo", "qlearning", "--set", "alpha"}, "--set: expected key=value"},
        BadInput{{"--algo", "qlearning", "--seed", "-3"}, "--seed: expected a non-negative"},
        BadInput{{"--algo", "qlearning", "--bogus"}, "--bogus"},
        BadInput{{}, "--algo is required"}),
    CaseName);

TEST(TrainCommandTest, UnwritableOutIsAFailureNotBadInput) {
  const auto r = RunMcsweep(
      {"train", "--algo", "qlearning", "--episodes", "1", "--out", "/nonexistent-dir/x.csv"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos);
}

TEST(HelpTest, EveryCommandHasHelpWithAnExampleOfItself) {
  for (const std::string cmd :
       {"train", "rollout", "run", "coordinator", "worker", "submit", "status", "watch", "results",
        "cancel", "export", "report", "dashboard", "keygen", "evaluate", "play", "export-model"}) {
    const auto r = RunMcsweep({cmd, "--help"});
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("--"), std::string::npos) << cmd;
    EXPECT_NE(r.out.find("Example"), std::string::npos) << cmd;
    EXPECT_NE(r.out.find("mcsweep " + cmd + " "), std::string::npos) << cmd << ":\n" << r.out;
  }
  // The options a query is about come first; where it reads from and CURVE keys after.
  const auto results = RunMcsweep({"results", "--help"}).out;
  EXPECT_LT(results.find("--sort"), results.find("--coordinator"));
  EXPECT_LT(results.find("--coordinator"), results.find("--curve-server-key"));
  const auto top = RunMcsweep({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("rollout"), std::string::npos);
  const auto train = RunMcsweep({"train", "--help"});
  EXPECT_NE(train.out.find("epsilon_decay"), std::string::npos);
}

TEST(HelpTest, NoCommandIsAUsageError) { EXPECT_EQ(RunMcsweep({}).exit_code, 2); }

TEST(HelpTest, VersionAndUsageLinesNameTheProgramNotItsPath) {
  const auto version = RunMcsweep({"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("mcsweep ", 0), 0u) << version.out;
  EXPECT_NE(version.out.find('.'), std::string::npos) << version.out;  // a version number
  const auto help = RunMcsweep({"train", "--help"});
  EXPECT_NE(help.out.find("Usage: mcsweep train"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find(MCSWEEP_BINARY), std::string::npos);
  // Whole numbers are shown as such.
  for (const char* option : {"--episodes INT", "--max-steps INT", "--seed INT"}) {
    EXPECT_NE(help.out.find(option), std::string::npos) << option << "\n" << help.out;
  }
}

TEST(DashboardCommandTest, BadInputIsRefusedBeforeServingWithExitCode2) {
  test::TempDir dir;
  const auto missing = RunMcsweep({"dashboard", "--db", (dir.path() / "none.db").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no such database file"), std::string::npos) << missing.err;
  const std::string db = (dir.path() / "x.db").string();
  { std::ofstream(db) << ""; }
  const auto open = RunMcsweep({"dashboard", "--db", db, "--listen", "0.0.0.0:0"});
  EXPECT_EQ(open.exit_code, 2);
  EXPECT_NE(open.err.find("--token-file"), std::string::npos) << open.err;
  const auto bad = RunMcsweep({"dashboard", "--db", db, "--listen", "localhost"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("expected HOST:PORT"), std::string::npos) << bad.err;
  const std::string empty = (dir.path() / "token").string();
  { std::ofstream(empty) << "  \n"; }
  const auto no_token = RunMcsweep({"dashboard", "--db", db, "--token-file", empty});
  EXPECT_EQ(no_token.exit_code, 2);
  EXPECT_NE(no_token.err.find("empty"), std::string::npos) << no_token.err;
}

TEST(RolloutCommandTest, PrintsStatesAfterEachStepWithFullPrecision) {
  const auto r = RunMcsweep({"rollout", "--env", "MountainCar-v0", "--position", "-0.5",
                             "--velocity", "0", "--actions", "2,2,0,1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "step,action,position,velocity,reward,terminated");
  EXPECT_EQ(lines[1], "1,2,-0.49917684300416926,0.00082315699583074275,-1,0");
  EXPECT_EQ(lines[4], "4,1,-0.49684550006784745,0.00024629686449994268,-1,0");
}

TEST(RolloutCommandTest, StopsAtTermination) {
  const auto r = RunMcsweep({"rollout", "--env", "MountainCar-v0", "--position", "0.49",
                             "--velocity", "0.02", "--actions", "2,2,2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1], "1,2,0.51074843566653261,0.020748435666532672,-1,1");
}

TEST(RolloutCommandTest, ContinuousUsesRawActionForThePenalty) {
  const auto r = RunMcsweep({"rollout", "--env", "MountainCarContinuous-v0", "--position", "-0.5",
                             "--velocity", "0", "--actions", "0.5,2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1], "1,0.5,-0.49942684173583984,0.00057315698359161615,-0.025000000000000001,0");
  EXPECT_EQ(lines[2], "2,2,-0.49753481149673462,0.0018920262809842825,-0.40000000000000002,0");
}

class RolloutBadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(RolloutBadInputTest, ExitsTwoNamingTheOption) {
  std::vector<std::string> args = {"rollout"};
  args.insert(args.end(), GetParam().args.begin(), GetParam().args.end());
  const auto r = RunMcsweep(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(GetParam().message), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

INSTANTIATE_TEST_SUITE_P(
    All, RolloutBadInputTest,
    ::testing::Values(
        BadInput{{"--env", "CartPole-v1", "--position", "0", "--velocity", "0", "--actions", "1"},
                 "--env: unknown environment 'CartPole-v1'"},
        BadInput{
            {"--env", "MountainCar-v0", "--position", "0.7", "--velocity", "0", "--actions", "1"},
            "--position: expected a real number in [-1.2, 0.6], got '0.7'"},
        BadInput{
            {"--env", "MountainCar-v0", "--position", "0", "--velocity", "0.08", "--actions", "1"},
            "--velocity: expected a real number in [-0.07, 0.07], got '0.08'"},
        BadInput{
            {"--env", "MountainCar-v0", "--position", "0", "--velocity", "0", "--actions", "1,3"},
            "--actions: action 2 is '3'"},
        BadInput{
            {"--env", "MountainCar-v0", "--position", "0", "--velocity", "0", "--actions", "1,0.5"},
            "--actions: action 2 is '0.5'"},
        BadInput{{"--env", "MountainCarContinuous-v0", "--position", "0", "--velocity", "0",
                  "--actions", "0.5,abc"},
                 "--actions: action 2 is 'abc'"}),
    CaseName);

// Input that used to crash or hang: each is bad input, exit 2, naming what is wrong; nothing is
// created.
TEST(BadInputTest, EveryOptionAndFileIsBoundedBeforeUse) {
  test::TempDir dir;
  const std::string db = (dir.path() / "r.db").string();
  const std::string spec = (dir.path() / "s.yaml").string();
  std::ofstream(spec) << "name: s\nalgorithm: qlearning\nepisodes: 2\n";
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"run", "/dev/zero", "--db", db}, "/dev/zero: not a regular file"},
      {{"submit", "/dev/zero", "--coordinator", "tcp://127.0.0.1:9"}, "not a regular file"},
      {{"run", dir.path().string(), "--db", db}, "not a regular file"},
      {{"run", spec, "--db", db, "--threads", "100000"}, "--threads: Value 100000 not in range"},
      {{"worker", "--connect", "tcp://127.0.0.1:9", "--threads", "100000"}, "--threads"},
      {{"run", spec, "--db", db, "--threads", "0"}, "--threads: Value 0 not in range 1 to 1024"},
      {{"worker", "--connect", "tcp://127.0.0.1:9", "--exit-when-idle", "nan"},
       "--exit-when-idle: expected a number, got nan"},
      {{"worker", "--connect", "tcp://127.0.0.1:9", "--checkpoint-seconds", "nan"},
       "--checkpoint-seconds: expected a number, got nan"},
      {{"coordinator", "--db", db, "--stall-seconds", "nan"},
       "--stall-seconds: expected a number, got nan"},
      {{"results", "1", "--db", db, "--where", std::string(2000, 'k') + "=1"},
       "--where: at most 1,024 characters"},
      {{"results", "1", "--db", db, "--sort", std::string(2000, 'k')},
       "--sort: at most 1,024 characters"},
      {{"worker", "--connect", "tcp://127.0.0.1:9", "--name", std::string(250, 'n')},
       "--name: at most 100 characters"},
      {{"run", spec, "--db", ""}, "--db: must not be empty"},
      {{"status", "--db", ""}, "--db: must not be empty"},
      {{"status", "--coordinator", "tcp://127.0.0.1:9", "--timeout-ms", "0"}, "--timeout-ms"},
      {{"report", "1", "--db", db, "--max-curves", "1000"}, "--max-curves"},
  };
  for (const Case& c : cases) {
    const auto r = RunMcsweep(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args[0] << " " << c.args[1] << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(db));
  // A job no worker could hold: refused at validation, naming the parameter and the estimate.
  std::string layers;
  for (int i = 0; i < 64; ++i) layers += (i ? ", " : "") + std::string("4096");
  std::ofstream(spec, std::ios::trunc)
      << "name: huge\nalgorithm: dqn\nparameters:\n  hidden: [" << layers << "]\n";
  const auto huge = RunMcsweep({"run", spec, "--db", db});
  EXPECT_EQ(huge.exit_code, 2);
  EXPECT_NE(huge.err.find("a job would need about 16.2 GiB (hidden [4096 x 64]: 1057247235 "
                          "weights); the limit for one job is 4.0 GiB"),
            std::string::npos)
      << huge.err;
  EXPECT_FALSE(std::filesystem::exists(db));
  // train holds one run to the same estimate and limit, with the same words, before allocating.
  const auto huge_train =
      RunMcsweep({"train", "--algo", "dqn", "--set", "hidden=[" + layers + "]", "--episodes", "1"});
  EXPECT_EQ(huge_train.exit_code, 2) << huge_train.err;
  EXPECT_NE(huge_train.err.find("a job would need about 16.2 GiB (hidden [4096 x 64]: 1057247235 "
                                "weights); the limit for one job is 4.0 GiB"),
            std::string::npos)
      << huge_train.err;
  // An alias inside the node it names: a cycle that killed the process with SIGSEGV.
  std::ofstream(spec, std::ios::trunc)
      << "name: q\nalgorithm: qlearning\nepisodes: 10\nparameters: &p\n  alpha: *p\n";
  const auto cyclic = RunMcsweep({"run", spec, "--db", db});
  EXPECT_EQ(cyclic.exit_code, 2) << cyclic.err;
  EXPECT_NE(cyclic.err.find(":5: parameters.alpha: an alias inside the node it names"),
            std::string::npos)
      << cyclic.err;
  EXPECT_FALSE(std::filesystem::exists(db));
  std::ofstream(spec, std::ios::trunc) << "# " << std::string(2 << 20, 'x') << "\n";
  const auto big = RunMcsweep({"run", spec, "--db", db});
  EXPECT_EQ(big.exit_code, 2);
  EXPECT_NE(big.err.find("bytes; a sweep file has at most 1 MiB"), std::string::npos) << big.err;
  EXPECT_FALSE(std::filesystem::exists(db));
}

// --out replaces a regular file or creates one; anything else (a FIFO here: run as root, a
// device would do) is left as it is.
TEST(BadInputTest, OutReplacesOnlyARegularFile) {
  test::TempDir dir;
  const std::string fifo = (dir.path() / "pipe").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const auto train = RunMcsweep({"train", "--algo", "qlearning", "--episodes", "1", "--out", fifo});
  EXPECT_EQ(train.exit_code, 2);
  EXPECT_NE(train.err.find("--out " + fifo + ": not a regular file"), std::string::npos)
      << train.err;
  const std::string spec = (dir.path() / "s.yaml").string();
  std::ofstream(spec) << "name: s\nalgorithm: qlearning\nepisodes: 2\n";
  const std::string db = (dir.path() / "r.db").string();
  ASSERT_EQ(RunMcsweep({"run", spec, "--db", db}).exit_code, 0);
  for (const std::string command : {"report", "export"}) {
    std::vector<std::string> args = {command, "1", "--db", db, "--out", fifo};
    if (command == "export") args.push_back("--episodes");
    const auto r = RunMcsweep(args);
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.err;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  const std::string file = (dir.path() / "r.html").string();
  std::ofstream(file) << "old";
  EXPECT_EQ(RunMcsweep({"report", "1", "--db", db, "--out", file}).exit_code, 0);
  EXPECT_NE(test::ReadFile(file), "old");
}

}  // namespace
}  // namespace mcsweep
