#include "common/tpe.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/pareto.h"
#include "common/rng.h"

namespace mcsweep {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kPosInf = std::numeric_limits<double>::infinity();

// One parameter's search space in the coordinates the estimators work in: the value itself, its
// log for log_uniform, integers widened by half a step each side; a choice's option index.
struct Space {
  bool categorical = false;
  bool log = false;
  bool integer = false;
  double lo = 0, hi = 0;  // numeric, in internal coordinates
  size_t options = 0;     // categorical

  static Space Of(const ParamDistribution& d, const ParamSpec& p) {
    Space s;
    if (d.draw == ParamDraw::kChoice) {
      s.categorical = true;
      s.options = d.choices.size();
      return s;
    }
    s.log = d.draw == ParamDraw::kLogUniform;
    s.integer = p.type == ParamType::kInt;
    // An integer's range half a step wider each side, on a log scale too (as Optuna's).
    const double widen = s.integer ? 0.5 : 0.0;
    s.lo = s.log ? std::log(std::max(d.lo - widen, d.lo / 2)) : d.lo - widen;
    s.hi = s.log ? std::log(d.hi + widen) : d.hi + widen;
    return s;
  }
};

// `v` in internal coordinates; NaN when it is not in the space (a choice not offered).
double ToInternal(const Space& s, const ParamDistribution& d, const ParamValue& v) {
  if (s.categorical) {
    for (size_t i = 0; i < d.choices.size(); ++i) {
      if (d.choices[i] == v) return static_cast<double>(i);
    }
    return std::nan("");
  }
  const double x = std::holds_alternative<int64_t>(v)  ? static_cast<double>(std::get<int64_t>(v))
                   : std::holds_alternative<double>(v) ? std::get<double>(v)
                                                       : std::nan("");
  return s.log ? std::log(x) : x;
}

ParamValue FromInternal(const Space& s, const ParamDistribution& d, double x) {
  if (s.categorical) return d.choices[static_cast<size_t>(x)];
  const double v = s.log ? std::exp(x) : x;
  if (s.integer) {
    const auto lo = static_cast<int64_t>(std::ceil(d.lo)), hi = static_cast<int64_t>(d.hi);
    return std::clamp(static_cast<int64_t>(std::llround(v)), lo, hi);
  }
  return std::clamp(v, d.lo, d.hi);
}

double LogSumExp(const std::vector<double>& terms) {
  double top = kNegInf;
  for (const double t : terms) top = std::max(top, t);
  if (top == kNegInf) return kNegInf;
  double sum = 0;
  for (const double t : terms) sum += std::exp(t - top);
  return top + std::log(sum);
}

// Phi(z), the standard normal's distribution function.
double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// A Parzen estimator over whole configurations: one kernel per observation and one prior, each
// a product over the parameters of a truncated normal (numeric) or a smoothed point mass
// (categorical).
class Estimator {
 public:
  Estimator(const std::vector<Space>& spaces, const std::vector<std::vector<double>>& points,
            double prior_weight)
      : spaces_(spaces), prior_weight_(prior_weight) {
    const size_t n = points.size();
    // Optuna's default weights: equal below 25 observations, else the oldest ramp up to 1.
    std::vector<double> w(n, 1.0);
    if (n >= 25) {
      const size_t ramp = n - 25;
      for (size_t i = 0; i < ramp; ++i) {
        w[i] = ramp == 1 ? 1.0 / static_cast<double>(n)
                         : 1.0 / static_cast<double>(n) + (1.0 - 1.0 / static_cast<double>(n)) *
                                                              static_cast<double>(i) /
                                                              static_cast<double>(ramp - 1);
      }
    }
    w.push_back(prior_weight);
    const double total = std::accumulate(w.begin(), w.end(), 0.0);
    for (double& x : w) log_weights_.push_back(std::log(x / total));
    cumulative_.resize(w.size());
    double sum = 0;
    for (size_t i = 0; i < w.size(); ++i) cumulative_[i] = (sum += w[i] / total);

    mu_.assign(spaces.size(), {});
    sigma_.assign(spaces.size(), {});
    for (size_t p = 0; p < spaces.size(); ++p) {
      const Space& s = spaces[p];
      for (size_t i = 0; i < n; ++i) mu_[p].push_back(points[i][p]);
      if (s.categorical) {
        mu_[p].push_back(-1);  // the prior: uniform over the options
        continue;
      }
      mu_[p].push_back(0.5 * (s.lo + s.hi));
      // Each kernel as wide as its larger gap to a neighbour (the range's ends count), then
      // clipped to [range / min(100, 1 + kernels), range]; the prior as wide as the range.
      const double range = s.hi - s.lo;
      const double min_sigma = range / std::min(100.0, 1.0 + static_cast<double>(n + 1));
      std::vector<size_t> order(n + 1);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](size_t a, size_t b) { return mu_[p][a] < mu_[p][b]; });
      sigma_[p].assign(n + 1, range);
      for (size_t k = 0; k < order.size(); ++k) {
        const double m = mu_[p][order[k]];
        const double left = k == 0 ? s.lo : mu_[p][order[k - 1]];
        const double right = k + 1 == order.size() ? s.hi : mu_[p][order[k + 1]];
        // The lowest and the highest kernel as wide as the gap to their one neighbour: the
        // range's ends do not count (Optuna's consider_endpoints=False).
        double width = std::max(m - left, right - m);
        if (order.size() >= 2 && k == 0) width = right - m;
        if (order.size() >= 2 && k + 1 == order.size()) width = m - left;
        sigma_[p][order[k]] = std::clamp(width, min_sigma, range);
      }
      sigma_[p][n] = range;
    }
  }

  size_t SampleKernel(Rng& rng) const {
    const double u = rng.NextDouble();
    for (size_t i = 0; i < cumulative_.size(); ++i) {
      if (u < cumulative_[i]) return i;
    }
    return cumulative_.size() - 1;
  }

  double SampleParam(size_t p, size_t kernel, Rng& rng) const {
    const Space& s = spaces_[p];
    if (s.categorical) {
      // The kernel's point mass (prior_weight / options on every option, 1 on its own).
      const double own = mu_[p][kernel];
      const double share = prior_weight_ / static_cast<double>(s.options);
      const double total = prior_weight_ + (own >= 0 ? 1.0 : 0.0);
      double u = rng.NextDouble() * total;
      for (size_t c = 0; c < s.options; ++c) {
        u -= share + (static_cast<double>(c) == own ? 1.0 : 0.0);
        if (u < 0) return static_cast<double>(c);
      }
      return static_cast<double>(s.options - 1);
    }
    const double mu = mu_[p][kernel], sigma = sigma_[p][kernel];
    for (int tries = 0; tries < 100; ++tries) {
      const double x = mu + sigma * rng.Normal();
      if (x >= s.lo && x <= s.hi) return x;
    }
    return std::clamp(mu, s.lo, s.hi);
  }

  double LogKernel(size_t p, size_t kernel, double x) const {
    const Space& s = spaces_[p];
    if (s.categorical) {
      const double own = mu_[p][kernel];
      const double share = prior_weight_ / static_cast<double>(s.options);
      const double total = prior_weight_ + (own >= 0 ? 1.0 : 0.0);
      return std::log((share + (x == own ? 1.0 : 0.0)) / total);
    }
    const double mu = mu_[p][kernel], sigma = sigma_[p][kernel];
    const double mass = NormalCdf((s.hi - mu) / sigma) - NormalCdf((s.lo - mu) / sigma);
    if (s.integer && !s.log) {
      // The integer the value rounds to: the kernel's mass over its step, as Optuna's.
      const double v = std::round(x);
      const double bin = NormalCdf((std::min(v + 0.5, s.hi) - mu) / sigma) -
                         NormalCdf((std::max(v - 0.5, s.lo) - mu) / sigma);
      return std::log(std::max(bin, 1e-300)) - std::log(mass);
    }
    if (s.integer) x = std::log(std::round(std::exp(x)));  // on a log scale: at its integer
    // A kernel counts by its height, without its width's -log(sigma), as Optuna 3.1's truncated
    // normal computes it (optuna/samplers/_tpe/_truncnorm.py): a sparse region's wide kernels and
    // the prior weigh more against a cluster's narrow ones. Measured better on all three of
    // docs/search.md's functions, and what makes the same history give Optuna's proposals.
    const double z = (x - mu) / sigma;
    return -0.5 * z * z - 0.5 * std::log(2 * M_PI) - std::log(mass);
  }

  // log density of one parameter's value (the univariate estimator).
  double LogDensity(size_t p, double x) const {
    std::vector<double> terms(log_weights_.size());
    for (size_t k = 0; k < terms.size(); ++k) terms[k] = log_weights_[k] + LogKernel(p, k, x);
    return LogSumExp(terms);
  }
  // log density of a whole configuration (the multivariate estimator).
  double LogDensity(const std::vector<double>& xs) const {
    std::vector<double> terms(log_weights_.size());
    for (size_t k = 0; k < terms.size(); ++k) {
      terms[k] = log_weights_[k];
      for (size_t p = 0; p < xs.size(); ++p) terms[k] += LogKernel(p, k, xs[p]);
    }
    return LogSumExp(terms);
  }

 private:
  const std::vector<Space>& spaces_;
  double prior_weight_;
  std::vector<double> log_weights_, cumulative_;
  std::vector<std::vector<double>> mu_, sigma_;  // [parameter][kernel]
};

}  // namespace

Rng ProposalRng(uint64_t seed, int64_t batch, int64_t index) {
  uint64_t state = seed;
  SplitMix64(state);
  state ^= static_cast<uint64_t>(batch) * 0xd1b54a32d192ed03ULL;
  SplitMix64(state);
  state ^= static_cast<uint64_t>(index) * 0x8cb92ba72f3d8dd7ULL;
  return Rng(SplitMix64(state));
}

namespace {

// Which of `scores` (the first `real` of them scored; the rest this batch's earlier proposals,
// scored as the worst) are the good ones: the best TpeGoodCount(real) by score, ties to the
// earlier; with several objectives, MOTPE's split (Ozaki et al., GECCO 2020, as Optuna's
// multi-objective TPE): front by front, the front that does not fit whole by greedy hypervolume
// contribution.
std::vector<bool> GoodOnes(const std::vector<std::vector<double>>& scores, size_t real) {
  const size_t good_n = static_cast<size_t>(TpeGoodCount(static_cast<int64_t>(real)));
  std::vector<size_t> best;
  if (!scores.empty() && scores[0].size() > 1) {
    const std::vector<std::vector<double>> scored(scores.begin(),
                                                  scores.begin() + static_cast<long>(real));
    best = BestByHypervolume(scores, ReferenceBelow(scored), good_n);
  } else {
    std::vector<size_t> order(scores.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return scores[a][0] > scores[b][0]; });
    best.assign(order.begin(), order.begin() + static_cast<long>(std::min(good_n, order.size())));
  }
  std::vector<bool> good(scores.size(), false);
  for (const size_t i : best) good[i] = true;
  return good;
}

// One proposal from the estimators of the good and the bad `points` (GoodOnes): the candidate
// drawn from the good side with the largest l(x) / g(x), in internal coordinates.
std::vector<double> ProposeFromModel(const std::vector<Space>& spaces,
                                     const std::vector<std::vector<double>>& points,
                                     const std::vector<std::vector<double>>& scores, size_t real,
                                     const TpeOptions& options, Rng& rng) {
  const std::vector<bool> good = GoodOnes(scores, real);
  std::vector<std::vector<double>> good_points, bad_points;
  for (size_t i = 0; i < points.size(); ++i) {
    (good[i] ? good_points : bad_points).push_back(points[i]);
  }
  const Estimator l(spaces, good_points, options.prior_weight);
  const Estimator g(spaces, bad_points, options.prior_weight);
  std::vector<double> chosen(spaces.size());
  if (options.multivariate) {
    double best = kNegInf;
    for (int64_t c = 0; c < options.candidates; ++c) {
      const size_t kernel = l.SampleKernel(rng);
      std::vector<double> xs(spaces.size());
      for (size_t p = 0; p < spaces.size(); ++p) xs[p] = l.SampleParam(p, kernel, rng);
      const double score = l.LogDensity(xs) - g.LogDensity(xs);
      if (c == 0 || score > best) best = score, chosen = xs;
    }
    return chosen;
  }
  for (size_t p = 0; p < spaces.size(); ++p) {
    double best = kNegInf;
    for (int64_t c = 0; c < options.candidates; ++c) {
      const double x = l.SampleParam(p, l.SampleKernel(rng), rng);
      const double score = l.LogDensity(p, x) - g.LogDensity(p, x);
      if (c == 0 || score > best) best = score, chosen[p] = x;
    }
  }
  return chosen;
}

// The same as ProposeFromModel, univariate, over trials that may lack parameters: each
// parameter's estimators fit to the trials that have it (`present[i][p]`), split into good and
// bad among those, as Optuna's TPE treats a conditional parameter.
std::vector<double> ProposeFromPresent(const std::vector<Space>& spaces,
                                       const std::vector<std::vector<double>>& points,
                                       const std::vector<std::vector<bool>>& present,
                                       const std::vector<std::vector<double>>& scores, size_t real,
                                       const TpeOptions& options, Rng& rng) {
  std::vector<double> chosen(spaces.size());
  for (size_t p = 0; p < spaces.size(); ++p) {
    std::vector<std::vector<double>> have_scores;
    std::vector<double> have_points;
    size_t have_real = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!present[i][p]) continue;
      have_points.push_back(points[i][p]);
      have_scores.push_back(scores[i]);
      if (i < real) ++have_real;
    }
    const std::vector<bool> good = GoodOnes(have_scores, have_real);
    std::vector<std::vector<double>> good_points, bad_points;
    for (size_t i = 0; i < have_points.size(); ++i) {
      (good[i] ? good_points : bad_points).push_back({have_points[i]});
    }
    const std::vector<Space> space = {spaces[p]};  // outlives the estimators, which keep it
    const Estimator l(space, good_points, options.prior_weight);
    const Estimator g(space, bad_points, options.prior_weight);
    double best = kNegInf;
    for (int64_t c = 0; c < options.candidates; ++c) {
      const double x = l.SampleParam(0, l.SampleKernel(rng), rng);
      const double score = l.LogDensity(0, x) - g.LogDensity(0, x);
      if (c == 0 || score > best) best = score, chosen[p] = x;
    }
  }
  return chosen;
}

// `history` in internal coordinates: each usable trial's point, which parameters it has and
// its objectives (higher better), those outside the space or without finite scores left out.
// Returns how many objectives each has.
size_t ReadHistory(const std::vector<ParamDistribution>& distributions,
                   const std::vector<Space>& spaces, const std::vector<TpeTrial>& history,
                   std::vector<std::vector<double>>* points,
                   std::vector<std::vector<bool>>* present,
                   std::vector<std::vector<double>>* scores) {
  size_t objectives = 1;
  for (const TpeTrial& t : history) objectives = std::max(objectives, t.objectives.size());
  for (const TpeTrial& t : history) {
    const std::vector<double> s = objectives > 1 ? t.objectives : std::vector<double>{t.score};
    if (t.values.size() != distributions.size() || s.size() != objectives ||
        std::any_of(s.begin(), s.end(), [](double v) { return !std::isfinite(v); })) {
      continue;
    }
    std::vector<double> x;
    std::vector<bool> has(distributions.size(), true);
    for (size_t p = 0; p < distributions.size(); ++p) {
      has[p] = t.absent.empty() || !t.absent[p];
      x.push_back(has[p] ? ToInternal(spaces[p], distributions[p], t.values[p]) : 0.0);
    }
    if (std::any_of(x.begin(), x.end(), [](double v) { return std::isnan(v); })) continue;
    points->push_back(std::move(x));
    present->push_back(std::move(has));
    scores->push_back(s);
  }
  return objectives;
}

}  // namespace

int64_t TpeGoodCount(int64_t n) { return std::min<int64_t>((n + 9) / 10, 25); }

std::vector<std::vector<ParamValue>> ProposeTpeBatch(
    const std::vector<ParamDistribution>& distributions, const std::vector<const ParamSpec*>& specs,
    const std::vector<TpeTrial>& history, int64_t count, uint64_t seed, int64_t batch_index,
    const TpeOptions& options) {
  std::vector<Space> spaces;
  for (size_t p = 0; p < distributions.size(); ++p) {
    spaces.push_back(Space::Of(distributions[p], *specs[p]));
  }
  // The scored configurations in internal coordinates (those outside the space left out).
  std::vector<std::vector<double>> points;
  std::vector<std::vector<bool>> present;   // with conditional parameters: which each has
  std::vector<std::vector<double>> scores;  // each trial's objectives, higher better
  const size_t objectives = ReadHistory(distributions, spaces, history, &points, &present, &scores);
  // Conditional parameters (some trial lacks one, or proposals may): their own estimators.
  const bool conditional =
      static_cast<bool>(options.absent_of) ||
      std::any_of(present.begin(), present.end(), [](const std::vector<bool>& h) {
        return std::find(h.begin(), h.end(), false) != h.end();
      });
  const size_t real = points.size();
  // The constant liar's value: the worst seen, in each objective.
  std::vector<double> worst(objectives, scores.empty() ? 0.0 : kPosInf);
  for (const std::vector<double>& s : scores) {
    for (size_t k = 0; k < objectives; ++k) worst[k] = std::min(worst[k], s[k]);
  }

  std::vector<std::vector<ParamValue>> out;
  for (int64_t j = 0; j < count; ++j) {
    Rng rng = ProposalRng(seed, batch_index, j);
    std::vector<double> chosen(distributions.size());
    if (static_cast<int64_t>(real) < options.startup) {
      for (size_t p = 0; p < distributions.size(); ++p) {
        const ParamValue v = SampleDistribution(distributions[p], *specs[p], rng);
        chosen[p] = ToInternal(spaces[p], distributions[p], v);
      }
    } else if (conditional) {
      chosen = ProposeFromPresent(spaces, points, present, scores, real, options, rng);
    } else {
      chosen = ProposeFromModel(spaces, points, scores, real, options, rng);
    }
    std::vector<ParamValue> values;
    for (size_t p = 0; p < distributions.size(); ++p) {
      const bool given = static_cast<size_t>(j) < options.given.size() &&
                         p < options.given[j].size() && options.given[j][p].has_value();
      values.push_back(given ? *options.given[j][p]
                             : FromInternal(spaces[p], distributions[p], chosen[p]));
    }
    // The constant liar: the next proposals of this batch see this one as the worst so far.
    std::vector<double> x;
    for (size_t p = 0; p < distributions.size(); ++p) {
      x.push_back(ToInternal(spaces[p], distributions[p], values[p]));
    }
    std::vector<bool> has(distributions.size(), true);
    if (options.absent_of) {
      const std::vector<bool> absent = options.absent_of(values);
      for (size_t p = 0; p < has.size() && p < absent.size(); ++p) has[p] = !absent[p];
    }
    points.push_back(std::move(x));
    present.push_back(std::move(has));
    scores.push_back(worst);
    out.push_back(std::move(values));
  }
  return out;
}

}  // namespace mcsweep
