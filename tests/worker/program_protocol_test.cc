#include "worker/program_protocol.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mcsweep {
namespace {

TEST(ProgramProtocolTest, TheJobLineCarriesEverythingTheProgramIsTold) {
  ProgramJob job;
  job.job_id = 7;
  job.sweep_id = 2;
  job.seed = 18446744073709551615ULL;  // the largest seed survives JSON
  job.episodes = 500;
  job.params_json = R"({"lr":0.001,"hidden":[64,64]})";
  job.checkpoint_dir = "/tmp/j7";
  const auto first = nlohmann::json::parse(ProgramJobLine(job));
  EXPECT_EQ(first["version"], 2);
  EXPECT_EQ(first["job_id"], 7);
  EXPECT_EQ(first["sweep_id"], 2);
  EXPECT_EQ(first["seed"].get<uint64_t>(), 18446744073709551615ULL);
  EXPECT_EQ(first["episodes"], 500);
  EXPECT_EQ(first["params"]["lr"], 0.001);
  EXPECT_EQ(first["params"]["hidden"][1], 64);
  EXPECT_TRUE(first["resume"].is_null());
  EXPECT_EQ(first["checkpoint_dir"], "/tmp/j7");
  // Version 2: what it holds. Unpinned, one CPU, no GPU, no memory bound by default.
  EXPECT_EQ(first["resources"]["cpus"], 1);
  EXPECT_TRUE(first["resources"]["cpu_ids"].empty());
  EXPECT_TRUE(first["resources"]["gpus"].empty());
  EXPECT_TRUE(first["resources"]["memory_mib"].is_null());
  job.cpus = 2;
  job.cpu_ids = {4, 5};
  job.gpu_ids = {1};
  job.memory_mib = 2048;
  const auto held = nlohmann::json::parse(ProgramJobLine(job))["resources"];
  EXPECT_EQ(held["cpus"], 2);
  EXPECT_EQ(held["cpu_ids"], nlohmann::json::array({4, 5}));
  EXPECT_EQ(held["gpus"], nlohmann::json::array({1}));
  EXPECT_EQ(held["memory_mib"], 2048);
  job.resume = "/tmp/j7/ck-100";
  EXPECT_EQ(nlohmann::json::parse(ProgramJobLine(job))["resume"], "/tmp/j7/ck-100");
  EXPECT_EQ(nlohmann::json::parse(CheckpointRequestLine())["checkpoint"], true);
  EXPECT_EQ(nlohmann::json::parse(StopAfterLine(30))["stop_after"], 30);
}

TEST(ProgramProtocolTest, EpisodesAndCheckpointsAreRead) {
  auto e = ParseProgramLine(
      R"({"episode": 3, "reward": -120.5, "steps": 121, "metrics": {"loss": 0.25, "q.max": -3}})");
  ASSERT_TRUE(e.ok()) << e.status().message();
  const auto& episode = std::get<ProgramEpisode>(*e);
  EXPECT_EQ(episode.episode, 3);
  EXPECT_EQ(episode.reward, -120.5);
  EXPECT_EQ(episode.steps, 121);
  ASSERT_EQ(episode.metrics.size(), 2u);
  EXPECT_EQ(episode.metrics[0].first, "loss");
  EXPECT_EQ(episode.metrics[1].second, -3);
  auto c = ParseProgramLine(R"({"checkpoint": "ck/after-3.bin", "episode": 3})");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(std::get<ProgramCheckpoint>(*c).path, "ck/after-3.bin");
  EXPECT_EQ(std::get<ProgramCheckpoint>(*c).episode, 3);
  auto a = ParseProgramLine(R"({"artifact": "agent.npz", "episode": 9})");
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(std::get<ProgramArtifactFile>(*a).path, "agent.npz");
  EXPECT_EQ(std::get<ProgramArtifactFile>(*a).episode, 9);
  EXPECT_TRUE(ParseProgramLine(R"({"episode": 0, "reward": 1e300, "steps": 0})").ok());
}

TEST(ProgramProtocolTest, AnythingElseIsRefusedSayingWhat) {
  const std::string kNotFinite =
      "a number that is not finite (NaN or Infinity, which JSON has not): a reward and every "
      "metric must be finite";
  std::string many = R"({"episode": 0, "reward": 0, "steps": 0, "metrics": {)";
  for (int i = 0; i < 33; ++i)
    many += (i ? "," : "") + std::string("\"m") + std::to_string(i) + "\": 1";
  many += "}}";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"garbage", "not a JSON object"},
      {"[1, 2]", "not a JSON object"},
      {R"({"episode": 2, "reward": NaN, "steps": 1})", kNotFinite},
      {R"({"episode": 2, "reward": 1, "steps": 1, "metrics": {"x": -Infinity}})", kNotFinite},
      {R"({"episode": 2, "reward": "NaN", "steps": 1})", "reward: expected a number"},
      {R"({"reward": 1})", "neither an episode, a checkpoint nor an artifact (no \"episode\")"},
      {R"({"episode": 1, "steps": 3})", "reward: missing"},
      {R"({"episode": -1, "reward": 0, "steps": 0})",
       "episode: expected an integer in [0, 4611686018427387903]"},
      {R"({"episode": 1.5, "reward": 0, "steps": 0})", "episode: expected an integer"},
      {R"({"episode": 1, "reward": "x", "steps": 0})", "reward: expected a number"},
      {R"({"episode": 1, "reward": 0, "steps": 2000000000})",
       "steps: expected an integer in [0, 1000000000]"},
      {R"({"episode": 1, "reward": 0, "steps": 1, "rewards": 2})",
       "unknown key 'rewards'; an episode has episode, reward, steps and metrics"},
      {R"({"episode": 1, "reward": 0, "steps": 1, "metrics": [1]})",
       "metrics: expected an object of names and numbers"},
      {R"({"episode": 1, "reward": 0, "steps": 1, "metrics": {"a b": 1}})",
       "metrics: the name 'a b' is not 1 to 64 of letters, digits, '_', '.', '-'"},
      {R"({"episode": 1, "reward": 0, "steps": 1, "metrics": {"loss": null}})",
       "metrics.loss: expected a number"},
      {many, "metrics: 33 of them; at most 32"},
      {R"({"checkpoint": "", "episode": 1})",
       "checkpoint: expected a file path of 1 to 4096 bytes"},
      {R"({"checkpoint": true})", "checkpoint: expected a file path of 1 to 4096 bytes"},
      {R"({"checkpoint": "a"})", "episode: missing"},
      {R"({"checkpoint": "a", "episode": 1, "size": 3})",
       "unknown key 'size'; a checkpoint line has checkpoint and episode"},
      {R"({"artifact": "", "episode": 1})", "artifact: expected a file path of 1 to 4096 bytes"},
      {R"({"artifact": "agent.npz"})", "episode: missing"},
      {R"({"artifact": "a", "episode": 1, "format": "npz"})",
       "unknown key 'format'; an artifact line has artifact and episode"},
  };
  for (const auto& [line, message] : cases) {
    auto parsed = ParseProgramLine(line);
    ASSERT_FALSE(parsed.ok()) << line;
    EXPECT_EQ(parsed.status().code(), Status::Code::kInvalidArgument);
    EXPECT_EQ(parsed.status().message(), message) << line;
  }
}

}  // namespace
}  // namespace mcsweep
