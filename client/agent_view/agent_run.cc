#include "client/agent_view/agent_run.h"

#include <cmath>

#include "common/rng.h"

namespace mcsweep {
namespace {

bool Continuous(const AgentModel& model) {
  return model.environment() == MountainCarContinuous::kName;
}

// One episode of `Env` from `start`; `step` sees every step after the start.
template <typename Env, typename OnStep>
void Drive(AgentModel& model, const CarState& start, int64_t max_steps, OnStep step) {
  Env env;
  env.set_state(start);
  for (int64_t t = 0; t < max_steps; ++t) {
    const double action = model.Act(env.state());
    StepResult r;
    if constexpr (std::is_same_v<Env, MountainCar>) {
      r = env.Step(static_cast<int>(action));
    } else {
      r = env.Step(action);
    }
    step(action, env.state(), r);
    if (r.terminated) break;
  }
}

template <typename OnStep>
void DriveModel(AgentModel& model, const CarState& start, int64_t max_steps, OnStep step) {
  if (Continuous(model)) {
    Drive<MountainCarContinuous>(model, start, max_steps, step);
  } else {
    Drive<MountainCar>(model, start, max_steps, step);
  }
}

CarState Reset(bool continuous, Rng& rng) {
  if (continuous) {
    MountainCarContinuous env;
    env.Reset(rng);
    return env.state();
  }
  MountainCar env;
  env.Reset(rng);
  return env.state();
}

}  // namespace

int64_t GymTimeLimit(const AgentModel& model) {
  return Continuous(model) ? MountainCarContinuous::kGymTimeLimit : MountainCar::kGymTimeLimit;
}

std::vector<EvaluationEpisode> EvaluateSeed(AgentModel& model, uint64_t seed, int64_t episodes,
                                            int64_t max_steps) {
  std::vector<EvaluationEpisode> out;
  out.reserve(static_cast<size_t>(episodes));
  Rng rng(seed);
  const bool continuous = Continuous(model);
  for (int64_t k = 0; k < episodes; ++k) {
    EvaluationEpisode e;
    e.seed = seed;
    e.episode = k;
    DriveModel(model, Reset(continuous, rng), max_steps,
               [&e](double, const CarState&, const StepResult& r) {
                 e.total_reward += r.reward;
                 ++e.steps;
                 e.reached_goal = r.terminated;
               });
    out.push_back(e);
  }
  return out;
}

std::vector<AgentStep> PlayEpisode(AgentModel& model, const CarState& start, int64_t max_steps) {
  std::vector<AgentStep> steps = {AgentStep{start, std::nan(""), 0.0, false}};
  DriveModel(model, start, max_steps,
             [&steps](double action, const CarState& s, const StepResult& r) {
               steps.push_back(AgentStep{s, action, r.reward, r.terminated});
             });
  return steps;
}

CarState StartOf(const AgentModel& model, uint64_t seed, int64_t episode) {
  Rng rng(seed);
  CarState s;
  for (int64_t k = 0; k <= episode; ++k) s = Reset(Continuous(model), rng);
  return s;
}

double AgentMap::position(int column) const {
  const double width = MountainCarBounds::kMaxPosition - MountainCarBounds::kMinPosition;
  return MountainCarBounds::kMinPosition + width * (column + 0.5) / columns;
}

double AgentMap::velocity(int row) const {
  return -MountainCarBounds::kMaxSpeed + 2 * MountainCarBounds::kMaxSpeed * (row + 0.5) / rows;
}

AgentMap MapAgent(AgentModel& model, int columns, int rows) {
  AgentMap map;
  map.columns = columns;
  map.rows = rows;
  map.actions.reserve(static_cast<size_t>(columns) * rows);
  map.values.reserve(static_cast<size_t>(columns) * rows);
  map.learnt.reserve(static_cast<size_t>(columns) * rows);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const CarState s{map.position(c), map.velocity(r)};
      map.actions.push_back(model.Act(s));
      map.values.push_back(model.Value(s));
      map.learnt.push_back(model.Learnt(s));
    }
  }
  return map;
}

}  // namespace mcsweep
