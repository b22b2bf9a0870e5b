// NSGA-II (Deb, Pratap, Agarwal and Meyarivan, "A fast and elitist multiobjective genetic
// algorithm: NSGA-II", IEEE TEVC 2002) as a sweep's search (`method: nsga2`), with the operators
// Optuna's NSGAIISampler uses by default: generations of `population` configurations; the
// parents of each child drawn by binary tournament from the elite (the best `population` of all
// configurations scored so far, by front then crowding distance: the elitist selection over
// parents and offspring, generation after generation); uniform crossover (each parameter from
// either parent, swapped with probability 1/2); each parameter then resampled from its
// distribution with probability 1 / parameters (mutation). Until a whole first generation is
// scored, proposals are random draws.
//
// A generation is a function of the history and (seed, generation) alone, so it replays on any
// machine and with any number of workers. Pure; safe from any thread.
#ifndef MCSWEEP_COMMON_NSGA2_H_
#define MCSWEEP_COMMON_NSGA2_H_

#include <cstdint>
#include <vector>

#include "common/distribution.h"
#include "common/params.h"
#include "common/tpe.h"

namespace mcsweep {

// `count` configurations of generation `generation` after `history` (each trial's objectives,
// higher better; a trial with one objective may give it as `score`), for a population of
// `population`.
std::vector<std::vector<ParamValue>> ProposeNsga2Batch(
    const std::vector<ParamDistribution>& distributions, const std::vector<const ParamSpec*>& specs,
    const std::vector<TpeTrial>& history, int64_t count, uint64_t seed, int64_t generation,
    int64_t population);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_NSGA2_H_
