// `mcsweep play`: one episode of a stored agent, from a seed's start state or a given one, as
// CSV (one row per step, as `mcsweep rollout` prints the same actions from the same start) or as
// a self-contained page that animates it beside the agent's policy and value maps.
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <ostream>

#include "client/agent_view/agent_run.h"
#include "client/agent_view/agent_view.h"
#include "client/agent_view/model_size.h"
#include "client/agents/agent_source.h"
#include "client/agents/commands.h"
#include "client/command_util.h"
#include "common/text.h"

namespace mcsweep {
namespace {

constexpr int64_t kMaxPlaySteps = 100000;

// The start state the options give (a seed's, by default seed 0's).
StatusOr<CarState> StartState(const PlayOptions& o, const AgentModel& model) {
  if (o.position.empty() != o.velocity.empty()) {
    return Status::InvalidArgument("--position and --velocity: give both, or neither");
  }
  if (o.position.empty()) {
    auto seed = o.seed.empty() ? StatusOr<uint64_t>(uint64_t{0}) : ParseSeedOption(o.seed);
    if (!seed.ok()) return seed.status();
    return StartOf(model, *seed, 0);
  }
  const auto position = ParseDouble(o.position);
  if (!position || *position < MountainCarBounds::kMinPosition ||
      *position > MountainCarBounds::kMaxPosition) {
    return Status::InvalidArgument("--position: expected a real number in [-1.2, 0.6], got '" +
                                   o.position + "'");
  }
  const auto velocity = ParseDouble(o.velocity);
  if (!velocity || std::fabs(*velocity) > MountainCarBounds::kMaxSpeed) {
    return Status::InvalidArgument("--velocity: expected a real number in [-0.07, 0.07], got '" +
                                   o.velocity + "'");
  }
  return CarState{*position, *velocity};
}

Status CheckOptions(const PlayOptions& o) {
  if (o.format != "csv" && o.format != "html" && o.format != "json") {
    return Status::InvalidArgument("--format: expected csv, html or json, got '" + o.format + "'");
  }
  if (!o.seed.empty() && !o.position.empty()) {
    return Status::InvalidArgument("--seed and --position: give one of them");
  }
  if (o.max_steps < 0 || o.max_steps > kMaxPlaySteps) {
    return Status::InvalidArgument(
        fmt::format("--max-steps: expected 1 to {} (0: Gymnasium's limit), got {}", kMaxPlaySteps,
                    o.max_steps));
  }
  if (!o.out.empty()) return CheckOutPath(o.out, "--out");
  return Status::Ok();
}

std::string Csv(const std::vector<AgentStep>& steps, bool discrete) {
  std::string out = "step,position,velocity,action,reward\n";
  for (size_t k = 0; k < steps.size(); ++k) {
    const AgentStep& s = steps[k];
    std::string action, reward;
    if (k > 0) {
      action = discrete ? std::to_string(static_cast<int>(s.action)) : FormatDouble(s.action);
      reward = FormatDouble17(s.reward);
    }
    out += fmt::format("{},{},{},{},{}\n", k, FormatDouble17(s.state.position),
                       FormatDouble17(s.state.velocity), action, reward);
  }
  return out;
}

}  // namespace

int RunPlay(const PlayOptions& options, std::ostream& out, std::ostream& err) {
  const auto fail = [&err](const Status& s) { return Fail(err, "play", s); };
  if (const Status s = CheckOptions(options); !s.ok()) return fail(s);
  std::string path;
  auto reader = OpenAgentDatabase(options.db, &path);
  if (!reader.ok()) return fail(reader.status());
  auto job = LoadJobModel(**reader, options.job_id, TrainedModelSize);
  if (!job.ok()) return fail(job.status());
  AgentModel& model = *job->model;
  auto start = StartState(options, model);
  if (!start.ok()) return fail(start.status());
  const int64_t limit = options.max_steps > 0 ? options.max_steps : GymTimeLimit(model);
  const std::vector<AgentStep> steps = PlayEpisode(model, *start, limit);
  std::string text;
  if (options.format == "csv") {
    text = Csv(steps, model.environment() == MountainCar::kName);
  } else {
    const std::string title = fmt::format(
        "job {} ({}, trained with seed {}): {} steps from position {:.4f}, velocity {:.4f}",
        options.job_id, model.algorithm(), job->job.seed, steps.size() - 1, start->position,
        start->velocity);
    text = AgentViewData(model, title, steps);
    text = options.format == "json" ? text + "\n" : PlayPage(text);
  }
  if (options.out.empty()) {
    out << text;
    return 0;
  }
  std::ofstream file(options.out, std::ios::binary | std::ios::trunc);
  file << text;
  file.close();
  if (!file) return fail(Status::IoError("cannot write " + options.out));
  return 0;
}

}  // namespace mcsweep
