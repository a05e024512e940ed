// The maximum likelihood edge on one ray's intensity profile: the polar snake's
// EdgeLocator::likelihood (servo/segmentation/polar_snake.h), on a ray's samples pooled over its
// neighbours. At sample i (radius (i + 1/2 - win) steps from candidate edge 0) the summed
// intensity sum[i] of count[i] samples. Minus the log-likelihood of exponential intensities about
//   mu_i = A Phi(-t_i) + B exp(-t_i^2 / 2) + noise,
// t_i the sample's distance outside the edge over the blur (sigma_steps, along the ray), A the
// tissue's level, B the specular line's (with_line; else B = 0). The line is the boundary's own
// coherent echo: its mean intensity across the boundary is the squared PSF, whose standard
// deviation is that of the edge's blur (the step's mean intensity is the tissue blurred by the
// same |PSF|^2), so it needs no parameter of its own. Minimised over the candidate edges lo..hi
// and refined by a parabola. The display's black (grey 0) is read as its own intensity, above
// the noise (see PolarSnakeSettings::noise_intensity). Speckle statistics: Goodman, Speckle
// Phenomena in Optics, 2007, ch. 3; Wagner et al., IEEE Trans. Sonics Ultrason. 30(3), 1983.
#pragma once

#include <vector>

namespace usvs::servo {

class LikelihoodEdge {
 public:
  // Rounds of the coordinate ascent without a line: the ring's edge is within a step or two, and
  // 88 % of the default phantom's rays stop after the second round (their best confirmed).
  static constexpr int kLevelRounds = 3;
  // Most Fisher-scoring steps of the levels (A, B) with the line; they stop when the negative
  // log-likelihood falls by less than kLineTolerance (the candidates' scores differ by 0.1-10).
  static constexpr int kLineIterations = 20;
  static constexpr double kLineTolerance = 1e-4;

  // The edge in steps from candidate 0, within [lo, hi] (the candidates searched, whole steps;
  // `start` the first guess, the ring's choice). Without the line, a coordinate ascent: A at its
  // maximum likelihood for the current best candidate, every candidate scored at that A, until
  // the best stays (at most kLevelRounds); with it, each candidate's own (A, B). The sub-step
  // offset is a parabola's through the best and its neighbours' scores (within +-1/2).
  double locate(const std::vector<float>& sum, const std::vector<int>& count, int win, int start, int lo, int hi,
                double sigma_steps, double noise, bool with_line);

  // The tissue's level A at the maximum likelihood for the edge whose Phi per sample is phi (B = 0):
  // from the plateau's mean (Phi > 0.9: well inside the edge), at least an order of magnitude above
  // the noise, a fixed 4 steps of the fixed point A <- A sum(phi I / mu^2) / sum(phi n / mu) (the
  // likelihood's stationary condition; not iterated to convergence).
  static double level(const std::vector<float>& sum, const std::vector<int>& count, const double* phi, double noise);

  // The levels (A, B) of the tissue and the line at their maximum likelihood (A, B >= 0): from A
  // as level() finds it and B by least squares against the line's profile of the excess over
  // A Phi + noise, Fisher scoring in (A, B) with the step halved until the likelihood does not
  // fall, B held at 0 while the likelihood would take it below. (Four multiplicative fixed-point
  // steps, the first version, left the likelihood up to ~15 nats short of its maximum a step or
  // two from the edge: likelihood_edge_test.cc.)
  struct LineLevels {
    double tissue = 0, line = 0;  // A, B
    double nll = 0;               // minus the log-likelihood there
  };
  static LineLevels levels_with_line(const std::vector<float>& sum, const std::vector<int>& count, const double* phi,
                                     const double* line, double noise);

 private:
  std::vector<double> phi_of_lag_, line_of_lag_, log_mu_, inv_mu_, nll_;  // work buffers, reused across rays
};

}  // namespace usvs::servo
