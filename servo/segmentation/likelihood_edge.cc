#include "servo/segmentation/likelihood_edge.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace usvs::servo {

double LikelihoodEdge::locate(const std::vector<float>& sum, const std::vector<int>& count, int win, int start, int lo,
                              int hi, double sigma_steps, double noise, bool with_line) {
  const int m = static_cast<int>(sum.size());
  // Phi and the line depend on the lag i - j only (the candidates are whole steps apart): one
  // table per ray, phi_of_lag_[i - j + hi] for sample i and candidate j.
  const int lags = m + hi - lo;
  phi_of_lag_.resize(lags), line_of_lag_.resize(lags), log_mu_.resize(lags), inv_mu_.resize(lags);
  for (int lag = -hi; lag < m - lo; ++lag) {
    const double t = (lag + 0.5 - win) / sigma_steps;
    phi_of_lag_[lag + hi] = 0.5 * std::erfc(t / std::numbers::sqrt2);
    line_of_lag_[lag + hi] = with_line ? std::exp(-0.5 * t * t) : 0.0;
  }
  nll_.assign(hi - lo + 1, 0.0);
  int best = std::clamp(start, lo, hi);
  if (with_line) {
    // Each candidate with its own levels: a line fitted at one candidate is no line one or two
    // steps away (it is a PSF wide), so the levels are not shared across candidates.
    for (int j = lo; j <= hi; ++j) {
      const double* phi = &phi_of_lag_[hi - j];
      const double* line = &line_of_lag_[hi - j];
      nll_[j - lo] = levels_with_line(sum, count, phi, line, noise).nll;
    }
    best = lo + static_cast<int>(std::min_element(nll_.begin(), nll_.end()) - nll_.begin());
  } else {
    // Coordinate ascent: A near its maximum likelihood for the current edge (level()'s 4 steps),
    // then every candidate scored at that A, until the best candidate stays. The parabola below
    // is fitted to scores at one A, not each candidate's own: against the brute-force profile
    // likelihood, 0.1 step RMS and 0.25 worst (tests/servo/segmentation/likelihood_edge_test.cc).
    // At a fixed A the scores need one logarithm and one division per lag, not per sample and
    // candidate.
    int at = best;
    for (int round = 0; round < kLevelRounds; ++round) {
      const double A = level(sum, count, &phi_of_lag_[hi - at], noise);
      for (int lag = 0; lag < lags; ++lag) {
        const double mu = A * phi_of_lag_[lag] + noise;
        log_mu_[lag] = std::log(mu), inv_mu_[lag] = 1 / mu;
      }
      // nll_[j - lo] = sum_i count[i] log mu + sum[i] / mu at lag i - j + hi; the candidates
      // innermost, each its own accumulator (a loop the compiler vectorises).
      std::fill(nll_.begin(), nll_.end(), 0.0);
      for (int i = 0; i < m; ++i) {
        if (!count[i]) continue;
        const double c = count[i], si = sum[i];
        const double* l = &log_mu_[i + hi - lo];
        const double* r = &inv_mu_[i + hi - lo];
        for (int t = 0; t <= hi - lo; ++t) nll_[t] += c * l[-t] + si * r[-t];
      }
      best = lo + static_cast<int>(std::min_element(nll_.begin(), nll_.end()) - nll_.begin());
      if (best == at) break;
      at = best;
    }
  }
  const int b = best - lo;
  double offset = 0;
  if (b > 0 && b + 1 < static_cast<int>(nll_.size())) {
    const double curvature = nll_[b - 1] - 2 * nll_[b] + nll_[b + 1];
    if (curvature > 0) offset = std::clamp(0.5 * (nll_[b - 1] - nll_[b + 1]) / curvature, -0.5, 0.5);
  }
  return best + offset;
}

double LikelihoodEdge::level(const std::vector<float>& sum, const std::vector<int>& count, const double* phi,
                             double noise) {
  const int m = static_cast<int>(sum.size());
  double s_in = 0, n_in = 0;
  for (int i = 0; i < m; ++i)
    if (phi[i] > 0.9) s_in += sum[i], n_in += count[i];
  double A = n_in > 0 ? std::max(s_in / n_in, 10 * noise) : 1.0;
  for (int it = 0; it < 4; ++it) {
    double num = 0, den = 0;
    for (int i = 0; i < m; ++i) {
      if (!count[i]) continue;
      const double inv_mu = 1 / (A * phi[i] + noise), weight = phi[i] * inv_mu;
      num += weight * inv_mu * sum[i], den += weight * count[i];
    }
    if (den > 0 && num > 0) A *= num / den;
  }
  return A;
}

LikelihoodEdge::LineLevels LikelihoodEdge::levels_with_line(const std::vector<float>& sum, const std::vector<int>& count,
                                                            const double* phi, const double* line, double noise) {
  const int m = static_cast<int>(sum.size());
  const auto nll = [&](double a, double b) {
    double e = 0;
    for (int i = 0; i < m; ++i) {
      if (!count[i]) continue;
      const double mu = a * phi[i] + b * line[i] + noise;
      e += count[i] * std::log(mu) + sum[i] / mu;
    }
    return e;
  };
  double A = level(sum, count, phi, noise);
  double excess = 0, norm = 0;
  for (int i = 0; i < m; ++i) {
    excess += line[i] * (sum[i] - count[i] * (A * phi[i] + noise));
    norm += line[i] * line[i] * count[i];
  }
  double B = std::max(norm > 0 ? excess / norm : 0.0, 0.0);
  double e = nll(A, B);
  for (int it = 0; it < kLineIterations; ++it) {
    // The gradient of the negative log-likelihood and its Fisher information (the expected
    // Hessian, E[I] = mu: positive definite where the actual Hessian need not be).
    double g_a = 0, g_b = 0, f_aa = 0, f_ab = 0, f_bb = 0;
    for (int i = 0; i < m; ++i) {
      if (!count[i]) continue;
      const double inv_mu = 1 / (A * phi[i] + B * line[i] + noise);
      const double r = inv_mu * (count[i] - sum[i] * inv_mu), w = count[i] * inv_mu * inv_mu;
      g_a += phi[i] * r, g_b += line[i] * r;
      f_aa += w * phi[i] * phi[i], f_ab += w * phi[i] * line[i], f_bb += w * line[i] * line[i];
    }
    // B held at its bound 0 while the likelihood would take it below.
    const double det = f_aa * f_bb - f_ab * f_ab;
    const bool both = (B > 0 || g_b < 0) && det > 1e-12 * f_aa * f_bb;
    double d_a = 0, d_b = 0;
    if (both) d_a = -(f_bb * g_a - f_ab * g_b) / det, d_b = -(f_aa * g_b - f_ab * g_a) / det;
    else if (f_aa > 0) d_a = -g_a / f_aa;
    // The step, kept to A, B >= 0 and halved until the likelihood does not fall.
    double a = A, b = B, e_new = e;
    for (double t = 1; t > 1e-6; t *= 0.5) {
      a = std::max(A + t * d_a, 0.0), b = std::max(B + t * d_b, 0.0);
      e_new = nll(a, b);
      if (e_new <= e) break;
    }
    if (!(e_new <= e)) break;
    const bool converged = e - e_new < kLineTolerance;
    A = a, B = b, e = e_new;
    if (converged) break;
  }
  return {A, B, e};
}

}  // namespace usvs::servo
