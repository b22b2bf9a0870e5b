#include "common/cmaes.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/rng.h"
#include "common/tpe.h"

namespace mcsweep {
namespace {

using Vector = std::vector<double>;
using Matrix = std::vector<Vector>;  // row-major, square

Matrix Identity(size_t n) {
  Matrix m(n, Vector(n, 0.0));
  for (size_t i = 0; i < n; ++i) m[i][i] = 1.0;
  return m;
}

// The eigenvectors (columns of `b`) and eigenvalues (`d`) of the symmetric `c`, by cyclic Jacobi
// rotations in a fixed order: the same bits on every machine.
void SymmetricEigen(const Matrix& c, Matrix* b, Vector* d) {
  const size_t n = c.size();
  Matrix a = c;
  *b = Identity(n);
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0;
    for (size_t p = 0; p < n; ++p) {
      for (size_t q = p + 1; q < n; ++q) off += a[p][q] * a[p][q];
    }
    if (off < 1e-300) break;
    for (size_t p = 0; p < n; ++p) {
      for (size_t q = p + 1; q < n; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double cs = 1 / std::sqrt(t * t + 1), sn = t * cs;
        for (size_t k = 0; k < n; ++k) {  // a = J^T a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = cs * akp - sn * akq;
          a[k][q] = sn * akp + cs * akq;
        }
        for (size_t k = 0; k < n; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = cs * apk - sn * aqk;
          a[q][k] = sn * apk + cs * aqk;
        }
        for (size_t k = 0; k < n; ++k) {
          const double bkp = (*b)[k][p], bkq = (*b)[k][q];
          (*b)[k][p] = cs * bkp - sn * bkq;
          (*b)[k][q] = sn * bkp + cs * bkq;
        }
      }
    }
  }
  d->assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) (*d)[i] = std::max(a[i][i], 1e-300);
}

// The strategy's state between generations.
class Strategy {
 public:
  Strategy(size_t n, int64_t lambda, Vector mean)
      : n_(n),
        lambda_(lambda),
        mean_(std::move(mean)),
        c_(Identity(n)),
        b_(Identity(n)),
        d_(n, 1.0),
        pc_(n, 0.0),
        ps_(n, 0.0) {
    mu_ = lambda / 2;
    for (int64_t i = 0; i < mu_; ++i) {
      weights_.push_back(std::log((lambda + 1) / 2.0) - std::log(static_cast<double>(i + 1)));
    }
    const double sum = std::accumulate(weights_.begin(), weights_.end(), 0.0);
    double sq = 0;
    for (double& w : weights_) {
      w /= sum;
      sq += w * w;
    }
    mueff_ = 1 / sq;
    const double nd = static_cast<double>(n);
    cs_ = (mueff_ + 2) / (nd + mueff_ + 5);
    ds_ = 1 + 2 * std::max(0.0, std::sqrt((mueff_ - 1) / (nd + 1)) - 1) + cs_;
    cc_ = (4 + mueff_ / nd) / (nd + 4 + 2 * mueff_ / nd);
    c1_ = 2 / ((nd + 1.3) * (nd + 1.3) + mueff_);
    cmu_ = std::min(1 - c1_, 2 * (mueff_ - 2 + 1 / mueff_) / ((nd + 2) * (nd + 2) + mueff_));
    chi_ = std::sqrt(nd) * (1 - 1 / (4 * nd) + 1 / (21 * nd * nd));
  }

  int64_t lambda() const { return lambda_; }

  // Member `rng`'s draw: m + sigma B D z, resampled into the cube up to 100 times, then clipped.
  Vector Sample(Rng& rng) const {
    Vector x(n_);
    for (int attempt = 0; attempt < 100; ++attempt) {
      Vector z(n_);
      for (double& v : z) v = rng.Normal();
      for (size_t i = 0; i < n_; ++i) {
        double y = 0;
        for (size_t k = 0; k < n_; ++k) y += b_[i][k] * std::sqrt(d_[k]) * z[k];
        x[i] = mean_[i] + sigma_ * y;
      }
      if (std::all_of(x.begin(), x.end(), [](double v) { return v >= 0 && v <= 1; })) return x;
    }
    for (double& v : x) v = std::clamp(v, 0.0, 1.0);
    return x;
  }

  // One generation told: its members' points and scores (higher better). Returns whether the
  // strategy should stop (it no longer improves).
  bool Tell(const std::vector<CmaTrial>& members) {
    std::vector<size_t> order(members.size());
    std::iota(order.begin(), order.end(), 0);
    const auto score = [&](size_t i) {
      const double s = members[i].score;
      return std::isnan(s) ? -INFINITY : s;
    };
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return score(a) > score(b); });
    // y_i = (x_i - m) / sigma, and their weighted mean.
    std::vector<Vector> y(static_cast<size_t>(mu_), Vector(n_));
    Vector yw(n_, 0.0);
    for (int64_t i = 0; i < mu_; ++i) {
      for (size_t k = 0; k < n_; ++k) {
        y[i][k] = (members[order[i]].x[k] - mean_[k]) / sigma_;
        yw[k] += weights_[i] * y[i][k];
      }
    }
    for (size_t k = 0; k < n_; ++k) mean_[k] += sigma_ * yw[k];
    // C^(-1/2) y_w = B D^(-1/2) B^T y_w.
    Vector bt(n_, 0.0), inv(n_, 0.0);
    for (size_t k = 0; k < n_; ++k) {
      for (size_t i = 0; i < n_; ++i) bt[k] += b_[i][k] * yw[i];
      bt[k] /= std::sqrt(d_[k]);
    }
    for (size_t i = 0; i < n_; ++i) {
      for (size_t k = 0; k < n_; ++k) inv[i] += b_[i][k] * bt[k];
    }
    const double a = std::sqrt(cs_ * (2 - cs_) * mueff_);
    double ps_norm = 0;
    for (size_t k = 0; k < n_; ++k) {
      ps_[k] = (1 - cs_) * ps_[k] + a * inv[k];
      ps_norm += ps_[k] * ps_[k];
    }
    ps_norm = std::sqrt(ps_norm);
    ++generation_;
    const double hs_bound = (1.4 + 2 / (static_cast<double>(n_) + 1)) * chi_;
    const bool hs =
        ps_norm / std::sqrt(1 - std::pow(1 - cs_, 2.0 * static_cast<double>(generation_))) <
        hs_bound;
    const double ac = std::sqrt(cc_ * (2 - cc_) * mueff_);
    for (size_t k = 0; k < n_; ++k) pc_[k] = (1 - cc_) * pc_[k] + (hs ? ac * yw[k] : 0.0);
    const double keep = 1 - c1_ - cmu_ + (hs ? 0.0 : c1_ * cc_ * (2 - cc_));
    for (size_t i = 0; i < n_; ++i) {
      for (size_t k = 0; k < n_; ++k) {
        double rank_mu = 0;
        for (int64_t m = 0; m < mu_; ++m) rank_mu += weights_[m] * y[m][i] * y[m][k];
        c_[i][k] = keep * c_[i][k] + c1_ * pc_[i] * pc_[k] + cmu_ * rank_mu;
      }
    }
    sigma_ *= std::exp(std::min(1.0, (cs_ / ds_) * (ps_norm / chi_ - 1)));
    SymmetricEigen(c_, &b_, &d_);
    // Whether it stops improving (the cmaes library's tolx, tolfun and conditioncov).
    best_.push_back(score(order.front()));
    const size_t window = 10 + static_cast<size_t>(std::ceil(30.0 * static_cast<double>(n_) /
                                                             static_cast<double>(lambda_)));
    bool flat = false;
    if (best_.size() >= window) {
      const auto [lo, hi] =
          std::minmax_element(best_.end() - static_cast<long>(window), best_.end());
      flat = std::isfinite(*lo) && *hi - *lo < 1e-12;
    }
    const double spread = score(order.front()) - score(order.back());
    bool tiny = true;
    for (size_t k = 0; k < n_; ++k) {
      tiny = tiny && sigma_ * std::sqrt(c_[k][k]) < 1e-12 && sigma_ * std::abs(pc_[k]) < 1e-12;
    }
    const auto [dmin, dmax] = std::minmax_element(d_.begin(), d_.end());
    return (flat && std::isfinite(spread) && spread < 1e-12) || tiny || *dmax / *dmin > 1e14;
  }

 private:
  size_t n_;
  int64_t lambda_, mu_ = 0;
  Vector mean_;
  double sigma_ = 1.0 / 6;
  Matrix c_, b_;
  Vector d_, pc_, ps_;
  Vector weights_;
  double mueff_ = 0, cs_ = 0, ds_ = 0, cc_ = 0, c1_ = 0, cmu_ = 0, chi_ = 0;
  int64_t generation_ = 0;
  Vector best_;  // each generation's best score
};

// The mean a restart starts from: uniform in the cube, from the search's seed and the restart.
Vector RestartMean(size_t n, uint64_t seed, int64_t restart) {
  Rng rng = ProposalRng(seed ^ 0x636d61657372ULL, -1 - restart, 0);  // "cmaesr": its own streams
  Vector m(n);
  for (double& v : m) v = rng.NextDouble();
  return m;
}

}  // namespace

int64_t CmaDefaultPopulation(size_t dims) {
  return 4 + static_cast<int64_t>(
                 std::floor(3 * std::log(static_cast<double>(std::max<size_t>(dims, 1)))));
}

CmaProposal ProposeCmaGeneration(size_t dims, const std::vector<CmaTrial>& history, uint64_t seed,
                                 const CmaOptions& options) {
  int64_t lambda = options.population > 0 ? options.population : CmaDefaultPopulation(dims);
  lambda = std::max<int64_t>(lambda, 2);
  int64_t restart = 0, generation = 0;
  Strategy strategy(dims, lambda, Vector(dims, 0.5));
  size_t at = 0;
  // Replayed: each whole generation of the history told, in order.
  while (history.size() - at >= static_cast<size_t>(strategy.lambda())) {
    const std::vector<CmaTrial> members(
        history.begin() + static_cast<long>(at),
        history.begin() + static_cast<long>(at) + strategy.lambda());
    at += static_cast<size_t>(strategy.lambda());
    ++generation;
    if (strategy.Tell(members) && options.restarts) {
      ++restart;
      strategy = Strategy(dims, strategy.lambda() * 2, RestartMean(dims, seed, restart));
    }
  }
  CmaProposal out;
  out.generation = generation;
  out.first = static_cast<int64_t>(history.size() - at);  // a generation cut short goes on
  for (int64_t j = out.first; j < strategy.lambda(); ++j) {
    Rng rng = ProposalRng(seed, generation, j);
    out.points.push_back(strategy.Sample(rng));
  }
  return out;
}

}  // namespace mcsweep
