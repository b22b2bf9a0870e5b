// TPE, the Tree-structured Parzen Estimator (Bergstra et al., "Algorithms for Hyper-Parameter
// Optimization", NIPS 2011), as Optuna's TPESampler describes it, written from that description.
//
// The configurations tried so far are split by their value (higher is better) into the good ones,
// the best gamma(n) = min(ceil(0.1 n), 25) of n, and the rest. Each side becomes a Parzen
// estimator over the search space: per numeric parameter a mixture of normals truncated to its
// range (one at each value tried, the older ones weighted less once there are more than 25, plus
// a prior: one normal at the range's centre as wide as the range), in log space for log_uniform;
// per choice, each option's weight plus a prior share. From the good side's estimator `candidates`
// values are drawn and the one with the largest l(x) / g(x) is proposed. Univariate (each
// parameter on its own) by default; multivariate draws a whole configuration from one kernel
// of every parameter at once and scores the product.
//
// Bandwidths: each kernel as wide as the larger gap to its neighbours among the values tried (the
// lowest and the highest: the gap to their one neighbour; the range's ends do not count),
// clipped to [range / min(100, 1 + kernels), range] (Optuna's "magic clip"). A kernel's density
// is its truncated normal's without the -log(sigma) of its width, as Optuna 3.1 computes it; an
// integer's is the kernel's mass over the value's step (its range half a step wider each side,
// on a log scale too). Given the same history, a proposal is drawn as Optuna 3.1's is
// (docs/search.md).
//
// Batches: a batch of proposals is a function of the history and (seed, batch index) alone, so
// the same history gives the same batch on any machine and whatever the number of workers. Within
// a batch, each proposal joins the history of the next ones with the worst value seen (a constant
// liar), so a batch spreads instead of proposing one point `batch` times. Until `startup`
// configurations have values, proposals are random draws from the same distributions.
//
// Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_TPE_H_
#define MCSWEEP_COMMON_TPE_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "common/distribution.h"
#include "common/params.h"
#include "common/rng.h"

namespace mcsweep {

struct TpeOptions {
  int64_t startup = 10;     // random configurations before the model is used (Optuna: 10)
  int64_t candidates = 24;  // drawn from l(x) per proposal (Optuna: 24)
  bool multivariate = false;
  double prior_weight = 1.0;
  // Per proposal of the batch (when given), the values it must take, by distribution: what the
  // next proposals of the batch see of it (`enqueue:`).
  std::vector<std::vector<std::optional<ParamValue>>> given;
  // With conditional parameters: which of a proposal's values (by distribution) do not exist in
  // it, so the next proposals of the batch see it as it runs. Unset: every one exists.
  std::function<std::vector<bool>(const std::vector<ParamValue>&)> absent_of;
};

// A configuration tried: its value of each distribution (in the sweep's order) and its score
// (higher better). Under several objectives, `objectives` holds each one's value (higher better)
// instead, and the good ones are MOTPE's (Ozaki et al., "Multiobjective tree-structured Parzen
// estimator for computationally expensive optimization problems", GECCO 2020): the best
// gamma(n) front by front, the front that does not fit whole cut by greedy hypervolume
// contribution, as Optuna's multi-objective TPESampler splits.
struct TpeTrial {
  std::vector<ParamValue> values;
  double score = 0;
  std::vector<double> objectives;
  // By distribution: the parameters it does not have (conditional ones; its value there is a
  // placeholder). Empty: it has every one. TPE models each parameter over the trials that have
  // it, as Optuna's does.
  std::vector<bool> absent;
};

// `count` configurations (each a value per distribution, in order) to try after `history`.
// `specs[i]` is the declared parameter of `distributions[i]`, whose type the values take.
std::vector<std::vector<ParamValue>> ProposeTpeBatch(
    const std::vector<ParamDistribution>& distributions, const std::vector<const ParamSpec*>& specs,
    const std::vector<TpeTrial>& history, int64_t count, uint64_t seed, int64_t batch_index,
    const TpeOptions& options);

// The generator of proposal `index` of batch `batch` of a search seeded `seed`: its own stream,
// whatever came before (TPE's and NSGA-II's proposals each draw from one).
Rng ProposalRng(uint64_t seed, int64_t batch, int64_t index);

// How many of `n` scored configurations are the good ones: min(ceil(0.1 n), 25).
int64_t TpeGoodCount(int64_t n);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_TPE_H_
