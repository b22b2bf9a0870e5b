// A stored agent at work: its episodes from start states drawn from given seeds (what
// `mcsweep evaluate` measures) and one episode step by step (what `mcsweep play` shows). The
// agent acts as its model says (worker/model.h: greedy, or the mean action) and learns nothing.
//
// Start states: the episode k of seed s starts where the (k+1)-th Reset of Rng(s) puts the car,
// so an evaluation is the same on any machine and with any number of threads, and two jobs
// evaluated on the same seeds meet the same starts. One thread per model.
#ifndef MCSWEEP_CLIENT_AGENT_VIEW_AGENT_RUN_H_
#define MCSWEEP_CLIENT_AGENT_VIEW_AGENT_RUN_H_

#include <cstdint>
#include <vector>

#include "common/records.h"
#include "worker/model.h"
#include "worker/mountain_car.h"

namespace mcsweep {

// The step limit of the model's environment in Gymnasium (200, or 999 for the continuous car).
int64_t GymTimeLimit(const AgentModel& model);

// `episodes` episodes of `model` from the starts of `seed`, each cut at `max_steps` steps.
std::vector<EvaluationEpisode> EvaluateSeed(AgentModel& model, uint64_t seed, int64_t episodes,
                                            int64_t max_steps);

// One step of an episode: the action taken in the previous step's state, the state it led to
// and its reward. A trajectory's first step is the start state, with no action (NaN).
struct AgentStep {
  CarState state;
  double action = 0;
  double reward = 0;
  bool terminated = false;
};

// One episode of `model` from `start`, cut at `max_steps` steps: the start, then every step.
std::vector<AgentStep> PlayEpisode(AgentModel& model, const CarState& start, int64_t max_steps);

// The agent over the state space: its action and value at the centres of a `columns` x `rows`
// grid of positions [-1.2, 0.6] by velocities [-0.07, 0.07], row-major from the lowest
// velocity (row 0) and the lowest position (column 0).
struct AgentMap {
  int columns = 0, rows = 0;
  std::vector<double> actions, values;
  std::vector<bool> learnt;  // per cell: whether training ever updated it (AgentModel::Learnt)
  double position(int column) const;
  double velocity(int row) const;
};
AgentMap MapAgent(AgentModel& model, int columns, int rows);

// The start state of episode `episode` of `seed`, as EvaluateSeed draws it.
CarState StartOf(const AgentModel& model, uint64_t seed, int64_t episode);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENT_VIEW_AGENT_RUN_H_
