// Several objectives at once: Pareto dominance, the non-dominated fronts and the crowding
// distance of NSGA-II (Deb, Pratap, Agarwal and Meyarivan, "A fast and elitist multiobjective
// genetic algorithm: NSGA-II", IEEE TEVC 2002), and the hypervolume a set of points dominates
// (the measure of a front; MOTPE's split, Ozaki et al., GECCO 2020, selects by it).
//
// Points are vectors of values each oriented higher-is-better (Objective::Oriented), none NaN.
// Ties go to the lower index everywhere, so every order here replays exactly. Pure functions;
// safe from any thread.
#ifndef MCSWEEP_COMMON_PARETO_H_
#define MCSWEEP_COMMON_PARETO_H_

#include <cstddef>
#include <vector>

namespace mcsweep {

using Point = std::vector<double>;

// Whether `a` dominates `b`: at least as good in every objective and better in one.
bool Dominates(const Point& a, const Point& b);

// Each point's front: 0 for the non-dominated ones, 1 for those only they dominate, and so on
// (the fast non-dominated sort).
std::vector<int> NondominatedRanks(const std::vector<Point>& points);

// NSGA-II's crowding distance of each of `members` (indices into `points`, one front): the sum
// over objectives of the gap between its neighbours, normalised by the objective's range; the
// extremes of each objective infinite.
std::vector<double> CrowdingDistances(const std::vector<Point>& points,
                                      const std::vector<size_t>& members);

// The indices of `points` in NSGA-II's order: by front, then the larger crowding distance.
std::vector<size_t> Nsga2Order(const std::vector<Point>& points);

// The volume `points` dominate above `reference` (below every point in every objective counts;
// a point not above it in some objective adds nothing), exactly, by slicing one objective at a
// time (fine for the fronts of a sweep: hundreds of points in two or three objectives).
double Hypervolume(const std::vector<Point>& points, const Point& reference);

// MOTPE's good ones: the `count` best of `points` (fewer when there are fewer), front by front;
// of the front that does not fit whole, greedily the point that adds the most hypervolume (above
// `reference`) to those taken before it (the greedy solution of the hypervolume subset selection
// problem), ties to the lower index. In the order taken.
std::vector<size_t> BestByHypervolume(const std::vector<Point>& points, const Point& reference,
                                      size_t count);

// A reference point below every one of `points`: each objective's worst value less a tenth of
// its range (or 1 where the range is 0). `points` non-empty.
Point ReferenceBelow(const std::vector<Point>& points);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_PARETO_H_
