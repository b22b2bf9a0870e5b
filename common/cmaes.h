// CMA-ES, the covariance matrix adaptation evolution strategy (Hansen, "The CMA Evolution
// Strategy: A Tutorial", 2016), as Optuna's CmaEsSampler runs it: the search space scaled to the
// unit cube (a log scale's logarithm, an integer's range widened by half a step each side), the
// mean starting at its centre with sigma 1/6, a population of 4 + floor(3 ln n), a generation
// being one batch. With restarts (IPOP, Auger and Hansen 2005), a generation that stops
// improving (its best scores flat over 10 + ceil(30 n / lambda) generations, sigma too small to
// move, or the covariance's condition over 1e14) starts the strategy again at a random mean with
// twice the population.
//
// Deterministic in parallel: the strategy's state is replayed from the start over every
// configuration tried, in order, each generation updated from its members' stored values and
// scores, so the next generation depends only on what is stored; member j of generation g is
// drawn from its own stream (ProposalRng(seed, g, j)), resampled within the cube up to 100 times
// and then clipped. The eigendecomposition is a scalar cyclic Jacobi's, the same bits on any
// machine (no SIMD library's summation order). Weights are the standard positive ones (no active
// CMA). Pure functions; safe from any thread.
#ifndef MCSWEEP_COMMON_CMAES_H_
#define MCSWEEP_COMMON_CMAES_H_

#include <cstdint>
#include <vector>

namespace mcsweep {

struct CmaOptions {
  int64_t population = 0;  // 0: 4 + floor(3 ln n)
  bool restarts = true;    // IPOP
};

// A configuration tried: its point in the unit cube and its score (higher better; -inf or NaN
// for none: it ranks last in its generation).
struct CmaTrial {
  std::vector<double> x;
  double score = 0;
};

// The next members to propose after `history` (the search's every configuration, in the order
// tried) in `dims` dimensions: the rest of the generation `history` ends inside, or the whole
// next one. `generation` is its index (counting across restarts), `first` its first member's.
struct CmaProposal {
  int64_t generation = 0;
  int64_t first = 0;
  std::vector<std::vector<double>> points;  // in the unit cube
};
CmaProposal ProposeCmaGeneration(size_t dims, const std::vector<CmaTrial>& history, uint64_t seed,
                                 const CmaOptions& options);

// The default population in `dims` dimensions: 4 + floor(3 ln n).
int64_t CmaDefaultPopulation(size_t dims);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_CMAES_H_
