#include "servo/segmentation/likelihood_edge.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

namespace usvs::servo {
namespace {

// The snake's shape of a pooled ray profile: kSamples samples, the boxes kWin wide, candidates
// kLo..kHi about the ring's choice kStart (soft-tissue-bmode's: a 21-state band, 8-step boxes,
// refined within +-4 steps).
constexpr int kWin = 8, kSamples = 21 + 2 * kWin, kStart = 10, kLo = 6, kHi = 14;
constexpr double kNoise = 2e-3;

struct Profile {
  std::vector<float> sum;
  std::vector<int> count;
};

// The model's mean intensity at sample i for an edge at `edge` steps from candidate 0, written
// from the header's formula (no lag tables): A Phi(-t) + B exp(-t^2 / 2) + noise, t = (i + 1/2 -
// win - edge) / sigma.
double mean_intensity(int i, double edge, double sigma, double A, double B) {
  const double t = (i + 0.5 - kWin - edge) / sigma;
  return A * 0.5 * std::erfc(t / std::numbers::sqrt2) + B * std::exp(-0.5 * t * t) + kNoise;
}

// `pool` exponential intensities per sample about the model's mean (fully developed speckle),
// one in nine samples missing (a pooled neighbour off its grid).
Profile draw(double edge, double sigma, double A, double B, int pool, std::mt19937& rng) {
  Profile p{std::vector<float>(kSamples, 0.f), std::vector<int>(kSamples, 0)};
  std::exponential_distribution<double> unit(1.0);
  for (int i = 0; i < kSamples; ++i) {
    const int n = pool - (i % 9 == 4);
    for (int s = 0; s < n; ++s) p.sum[i] += static_cast<float>(mean_intensity(i, edge, sigma, A, B) * unit(rng));
    p.count[i] = n;
  }
  return p;
}

// Minus the log-likelihood of the profile for candidate j at levels (A, B).
double nll(const Profile& p, int j, double sigma, double A, double B) {
  double e = 0;
  for (int i = 0; i < kSamples; ++i) {
    if (!p.count[i]) continue;
    const double mu = mean_intensity(i, j, sigma, A, B);
    e += p.count[i] * std::log(mu) + p.sum[i] / mu;
  }
  return e;
}

// The minimum of f over [a, b] by golden section (f unimodal there), and where it is.
template <class F>
std::pair<double, double> golden_minimum(F f, double a, double b) {
  const double r = (std::sqrt(5.0) - 1) / 2;
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  for (int it = 0; it < 64; ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - r * (b - a), fc = f(c);
    else a = c, c = d, fc = fd, d = a + r * (b - a), fd = f(d);
  }
  return fc < fd ? std::make_pair(fc, c) : std::make_pair(fd, d);
}

// Brute force: each candidate's profile likelihood (its own levels, searched over log A, and
// log B when the line is in the model), the best candidate, and a parabola through its
// neighbours' profile values (the locator's sub-step rule: interior best, positive curvature,
// within +-1/2).
double brute_force_edge(const Profile& p, double sigma, bool with_line) {
  std::vector<double> profile;
  for (int j = kLo; j <= kHi; ++j) {
    const auto at_a = [&](double log_a) {
      if (!with_line) return nll(p, j, sigma, std::exp(log_a), 0);
      return golden_minimum([&](double log_b) { return nll(p, j, sigma, std::exp(log_a), std::exp(log_b)); }, -14, 14)
          .first;
    };
    profile.push_back(golden_minimum(at_a, -8, 8).first);
  }
  const int b = static_cast<int>(std::min_element(profile.begin(), profile.end()) - profile.begin());
  double offset = 0;
  if (b > 0 && b + 1 < static_cast<int>(profile.size())) {
    const double curvature = profile[b - 1] - 2 * profile[b] + profile[b + 1];
    if (curvature > 0) offset = std::clamp(0.5 * (profile[b - 1] - profile[b + 1]) / curvature, -0.5, 0.5);
  }
  return kLo + b + offset;
}

struct Agreement {
  int trials = 0, close = 0;  // close: within a tenth of a step
  double worst = 0, rms = 0;  // |locate - brute force| [steps]
};

// The locator against the brute-force profile likelihood on random profiles: edges within two
// steps of the ring's choice, blurs of 1-3 steps, tissue levels 0.3-3 (and lines 0-5 times the
// level), 3 rays pooled.
Agreement compare(bool with_line, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-2, 2), blur(1, 3), log_level(std::log(0.3), std::log(3.0)), ratio(0, 5);
  LikelihoodEdge locator;
  Agreement a;
  double square = 0;
  for (int trial = 0; trial < (with_line ? 40 : 200); ++trial) {
    const double sigma = blur(rng), A = std::exp(log_level(rng)), B = with_line ? ratio(rng) * A : 0;
    const Profile p = draw(kStart + offset(rng), sigma, A, B, 3, rng);
    const double found = locator.locate(p.sum, p.count, kWin, kStart, kLo, kHi, sigma, kNoise, with_line);
    const double expected = brute_force_edge(p, sigma, with_line);
    ++a.trials;
    a.close += std::abs(found - expected) < 0.1;
    a.worst = std::max(a.worst, std::abs(found - expected));
    square += (found - expected) * (found - expected);
  }
  a.rms = std::sqrt(square / a.trials);
  return a;
}

TEST(LikelihoodEdge, AgreesWithTheBruteForceProfileLikelihood) {
  // Without the line the locator scores every candidate at one A (the current best's), so its
  // parabola is not quite the profile likelihood's: measured, 0.1 step RMS and 0.25 worst (0.015
  // and 0.04 mm at the 0.15 mm step). Checked to fail: the score tables shifted by one lag (RMS
  // 1.4 steps) or the blur taken 20 % wider (0.74).
  const Agreement plain = compare(false, 11);
  std::printf("likelihood edge vs brute force: %d of %d within 0.1 step, |difference| RMS %.3f, worst %.3f steps\n",
              plain.close, plain.trials, plain.rms, plain.worst);
  EXPECT_LT(plain.rms, 0.15);
  EXPECT_LT(plain.worst, 0.4);
}

// Each candidate with its own (A, B), solved to their maximum likelihood: the brute force's own
// objective. (The first version's 4 + 4 multiplicative fixed-point steps left the likelihood up
// to ~15 nats short of its maximum a step or two inside the edge: 15 of 40 trials within 0.1
// step, RMS 0.69 and worst 1.5 steps.)
TEST(LikelihoodEdge, WithTheLineAgreesWithTheBruteForceProfileLikelihood) {
  const Agreement line = compare(true, 12);
  std::printf("likelihood edge with the line vs brute force: %d of %d within 0.1 step, |difference| RMS %.3f, "
              "worst %.3f steps\n",
              line.close, line.trials, line.rms, line.worst);
  EXPECT_EQ(line.close, line.trials);
  EXPECT_LT(line.rms, 0.02);
}

TEST(LikelihoodEdge, LevelIsTheMaximumLikelihoodTissueLevel) {
  // For a fixed edge, A from level()'s four fixed-point steps against the likelihood's own minimum.
  std::mt19937 rng(13);
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const double A = 0.3 + 2.7 * std::uniform_real_distribution<double>(0, 1)(rng), sigma = 2;
    const Profile p = draw(kStart, sigma, A, 0, 3, rng);
    std::vector<double> phi(kSamples);
    for (int i = 0; i < kSamples; ++i) phi[i] = 0.5 * std::erfc((i + 0.5 - kWin - kStart) / sigma / std::numbers::sqrt2);
    const double found = LikelihoodEdge::level(p.sum, p.count, phi.data(), kNoise);
    const double best = std::exp(golden_minimum([&](double log_a) { return nll(p, kStart, sigma, std::exp(log_a), 0); }, -8, 8).second);
    worst = std::max(worst, std::abs(found / best - 1));
  }
  std::printf("level() against the likelihood's minimum: worst relative difference %.2e\n", worst);
  EXPECT_LT(worst, 1e-3);
}

}  // namespace
}  // namespace usvs::servo
