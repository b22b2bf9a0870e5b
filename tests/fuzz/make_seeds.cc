// Writes the fuzz targets' seed corpora under the directory given: real frames of every message
// (as records of coordinator_fuzz: a worker registering, a sweep submitted, its job's episodes,
// checkpoint and end, the queries, under no keys and under CURVE), real checkpoints of each
// small trainer after two episodes, and dashboard requests. The sweep files' seeds are the
// shipped ones (make_seeds.sh copies them).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/transport.h"
#include "tests/fuzz/fuzz_setup.h"

namespace mcsweep {
namespace {

void Write(const std::filesystem::path& file, const std::string& bytes) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

std::string Record(uint8_t peer, const std::string& frame) {
  std::string r(1, static_cast<char>(peer));
  r += static_cast<char>(frame.size() & 0xff);
  r += static_cast<char>((frame.size() >> 8) & 0xff);
  return r + frame;
}

std::vector<std::pair<std::string, std::string>> Frames() {
  std::vector<std::pair<std::string, std::string>> out;
  const auto add = [&](const std::string& name, wire::Envelope e) {
    out.emplace_back(name, EncodeEnvelope(e));
  };
  wire::Envelope e;
  e.mutable_heartbeat()->set_slots(2);
  e.mutable_heartbeat()->set_busy(1);
  e.mutable_heartbeat()->set_worker("w");
  wire::RunningJob* r = e.mutable_heartbeat()->add_running();
  r->set_job_id(1);
  r->set_attempt(1);
  add("heartbeat", e);
  e.Clear();
  e.mutable_submit()->set_spec_yaml(
      "name: s\nalgorithm: qlearning\nepisodes: 3\nmax_steps: 100\nparameters:\n"
      "  alpha: [0.1, 0.5]\nscheduler:\n  type: median\n  min_episodes: 1\n");
  e.mutable_submit()->set_file_name("s.yaml");
  add("submit", e);
  e.Clear();
  e.mutable_batch()->set_job_id(1);
  e.mutable_batch()->set_attempt(1);
  e.mutable_batch()->set_batch_seq(1);
  for (int i = 0; i < 2; ++i) {
    wire::Episode* ep = e.mutable_batch()->add_episodes();
    ep->set_episode(i);
    ep->set_total_reward(-100);
    ep->set_steps(100);
    ep->set_epsilon(std::nan(""));
    ep->set_eval_reward(std::nan(""));
  }
  add("batch", e);
  e.Clear();
  e.mutable_checkpoint()->set_job_id(1);
  e.mutable_checkpoint()->set_attempt(1);
  e.mutable_checkpoint()->set_episodes(2);
  e.mutable_checkpoint()->set_data("state");
  e.mutable_checkpoint()->set_seq(2);
  add("checkpoint", e);
  e.Clear();
  e.mutable_finished()->set_job_id(1);
  e.mutable_finished()->set_attempt(1);
  e.mutable_finished()->set_ok(true);
  e.mutable_finished()->set_episodes(3);
  e.mutable_finished()->set_seq(3);
  add("finished", e);
  e.Clear();
  e.mutable_status_query()->set_sweep_id(1);
  add("status", e);
  e.Clear();
  e.mutable_results_query()->set_sweep_id(1);
  wire::ParamFilter* f = e.mutable_results_query()->add_where();
  f->set_key("alpha");
  f->set_value("0.1");
  add("results", e);
  e.Clear();
  e.mutable_episodes_query()->set_job_id(1);
  e.mutable_episodes_query()->set_limit(10);
  add("episodes", e);
  e.Clear();
  e.mutable_cancel()->set_sweep_id(1);
  add("cancel", e);
  return out;
}

}  // namespace
}  // namespace mcsweep

int main(int argc, char** argv) {
  using namespace mcsweep;
  if (argc != 2) return 2;
  const std::filesystem::path dir = argv[1];
  const auto frames = Frames();
  // One frame each, from a keyless peer; then the whole flow, keyless (workers and clients on
  // even peers) and under CURVE (the worker's key on peer 1, the client's on 3).
  std::string keyless, secured;
  for (const auto& [name, frame] : frames) {
    Write(dir / "coordinator" / name, frame);
    const bool from_client =
        name != "heartbeat" && name != "batch" && name != "checkpoint" && name != "finished";
    keyless += Record(from_client ? 2 : 0, frame);
    secured += Record(from_client ? 3 : 1, frame);
  }
  // The flow again after a heartbeat so that the job is assigned before its episodes arrive.
  Write(dir / "coordinator" / "flow-keyless", Record(0, frames[0].second) + keyless);
  Write(dir / "coordinator" / "flow-curve", Record(1, frames[0].second) + secured);
  for (size_t i = 0; i < Trainers().size(); ++i) {
    auto trainer = fuzz::SmallTrainer(i);
    trainer->TrainEpisode();
    trainer->TrainEpisode();
    Write(dir / "checkpoint" / Trainers()[i].name,
          std::string(1, static_cast<char>(i)) + trainer->SaveCheckpoint());
    // model_fuzz.cc's first byte names the trainer the job claims, in Trainers()'s order.
    Write(dir / "model" / Trainers()[i].name,
          std::string(1, static_cast<char>(i)) + trainer->SaveModel());
  }
  const std::vector<std::string> requests = {"/api/sweeps\n",
                                             "/api/sweeps/1\n",
                                             "/api/sweeps/1/curves\nwidth=2&jobs=1,2&from=0,1",
                                             "/api/jobs/1/episodes\nafter=1&limit=3",
                                             "/\n",
                                             "/api/sweeps/99\n"};
  for (size_t i = 0; i < requests.size(); ++i) {
    Write(dir / "dashboard" / ("request-" + std::to_string(i)), std::string(1, '\0') + requests[i]);
  }
  const std::vector<std::string> texts = {"127.0.0.1:8080", "[::1]:9", "tcp://127.0.0.1:*",
                                          "ipc:///tmp/x", "inproc://a"};
  for (size_t i = 0; i < texts.size(); ++i) {
    Write(dir / "dashboard" / ("address-" + std::to_string(i)), std::string(1, '\1') + texts[i]);
  }
  const std::vector<std::string> numbers = {"42", "-1e-5", "0x10", "[24, 48]", "true", "1e400"};
  for (size_t i = 0; i < numbers.size(); ++i) {
    Write(dir / "dashboard" / ("number-" + std::to_string(i)), std::string(1, '\2') + numbers[i]);
  }
  return 0;
}
