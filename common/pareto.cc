#include "common/pareto.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace mcsweep {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The hypervolume of `points` above `reference` in their first `d` objectives (all above it).
double SlicedVolume(std::vector<Point> points, const Point& reference, size_t d) {
  if (points.empty()) return 0;
  if (d == 1) {
    double best = reference[0];
    for (const Point& p : points) best = std::max(best, p[0]);
    return best - reference[0];
  }
  // Highest last objective first: each slice down to the next point's level is dominated by
  // the points above it, in the first d - 1 objectives.
  std::stable_sort(points.begin(), points.end(),
                   [d](const Point& a, const Point& b) { return a[d - 1] > b[d - 1]; });
  double volume = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const double next = i + 1 < points.size() ? points[i + 1][d - 1] : reference[d - 1];
    const double height = points[i][d - 1] - next;
    if (height <= 0) continue;
    const std::vector<Point> above(points.begin(), points.begin() + static_cast<long>(i) + 1);
    volume += height * SlicedVolume(above, reference, d - 1);
  }
  return volume;
}

}  // namespace

bool Dominates(const Point& a, const Point& b) {
  bool better = false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (a[k] < b[k]) return false;
    better = better || a[k] > b[k];
  }
  return better;
}

std::vector<int> NondominatedRanks(const std::vector<Point>& points) {
  const size_t n = points.size();
  std::vector<std::vector<size_t>> dominated(n);  // those each point dominates
  std::vector<int> count(n, 0);                   // how many dominate each point
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i != j && Dominates(points[i], points[j])) {
        dominated[i].push_back(j);
        ++count[j];
      }
    }
  }
  std::vector<int> rank(n, 0);
  std::vector<size_t> front;
  for (size_t i = 0; i < n; ++i) {
    if (count[i] == 0) front.push_back(i);
  }
  for (int r = 0; !front.empty(); ++r) {
    std::vector<size_t> next;
    for (const size_t i : front) {
      rank[i] = r;
      for (const size_t j : dominated[i]) {
        if (--count[j] == 0) next.push_back(j);
      }
    }
    std::sort(next.begin(), next.end());
    front = std::move(next);
  }
  return rank;
}

std::vector<double> CrowdingDistances(const std::vector<Point>& points,
                                      const std::vector<size_t>& members) {
  std::vector<double> distance(members.size(), 0);
  if (members.empty()) return distance;
  const size_t objectives = points[members[0]].size();
  for (size_t k = 0; k < objectives; ++k) {
    std::vector<size_t> order(members.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return points[members[a]][k] < points[members[b]][k];
    });
    const double lo = points[members[order.front()]][k], hi = points[members[order.back()]][k];
    distance[order.front()] = distance[order.back()] = kInf;
    if (!(hi > lo)) continue;
    for (size_t i = 1; i + 1 < order.size(); ++i) {
      distance[order[i]] +=
          (points[members[order[i + 1]]][k] - points[members[order[i - 1]]][k]) / (hi - lo);
    }
  }
  return distance;
}

std::vector<size_t> Nsga2Order(const std::vector<Point>& points) {
  const std::vector<int> rank = NondominatedRanks(points);
  std::vector<double> crowding(points.size(), 0);
  const int fronts = rank.empty() ? 0 : *std::max_element(rank.begin(), rank.end()) + 1;
  for (int r = 0; r < fronts; ++r) {
    std::vector<size_t> members;
    for (size_t i = 0; i < points.size(); ++i) {
      if (rank[i] == r) members.push_back(i);
    }
    const std::vector<double> d = CrowdingDistances(points, members);
    for (size_t m = 0; m < members.size(); ++m) crowding[members[m]] = d[m];
  }
  std::vector<size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (rank[a] != rank[b]) return rank[a] < rank[b];
    return crowding[a] > crowding[b];
  });
  return order;
}

double Hypervolume(const std::vector<Point>& points, const Point& reference) {
  std::vector<Point> above;
  for (const Point& p : points) {
    bool in = true;
    for (size_t k = 0; k < reference.size(); ++k) in = in && p[k] > reference[k];
    if (in) above.push_back(p);
  }
  return SlicedVolume(std::move(above), reference, reference.size());
}

std::vector<size_t> BestByHypervolume(const std::vector<Point>& points, const Point& reference,
                                      size_t count) {
  const std::vector<int> rank = NondominatedRanks(points);
  const int fronts = rank.empty() ? 0 : *std::max_element(rank.begin(), rank.end()) + 1;
  std::vector<size_t> order;
  for (int r = 0; r < fronts && order.size() < count; ++r) {
    std::vector<size_t> left;
    for (size_t i = 0; i < points.size(); ++i) {
      if (rank[i] == r) left.push_back(i);
    }
    if (order.size() + left.size() <= count) {  // the whole front
      order.insert(order.end(), left.begin(), left.end());
      continue;
    }
    std::vector<Point> taken;
    double volume = 0;
    while (order.size() < count) {
      size_t best = 0;
      double best_gain = -kInf;
      for (size_t c = 0; c < left.size(); ++c) {
        taken.push_back(points[left[c]]);
        const double gain = Hypervolume(taken, reference) - volume;
        taken.pop_back();
        if (gain > best_gain) best_gain = gain, best = c;
      }
      taken.push_back(points[left[best]]);
      volume += best_gain;
      order.push_back(left[best]);
      left.erase(left.begin() + static_cast<long>(best));
    }
  }
  return order;
}

Point ReferenceBelow(const std::vector<Point>& points) {
  Point reference(points[0].size());
  for (size_t k = 0; k < reference.size(); ++k) {
    double lo = kInf, hi = -kInf;
    for (const Point& p : points) lo = std::min(lo, p[k]), hi = std::max(hi, p[k]);
    reference[k] = lo - (hi > lo ? 0.1 * (hi - lo) : 1.0);
  }
  return reference;
}

}  // namespace mcsweep
