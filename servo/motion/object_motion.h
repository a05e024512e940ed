// Physiological motion of the object: its displacement M(t) in its own rest frame, so that the
// object frame in the world is X_WO(t) = X_WO(rest) * M(t) and the probe pose the slicer needs is
// X_OS(t) = X_WO(t)^-1 X_WS. Poses follow shared/method.md (t in metres, theta*u in radians).
// Pure functions of time: one motion is shared read-only by every thread.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "servo/se3.h"

namespace usvs::servo {

// The breathing model of Lujan et al. (Med. Phys. 26(5), 1999, eq. 1):
//   z(t) = z0 - b cos^(2n)(pi t / T - phi)
// b: peak-to-peak amplitude [m], T: period [s], n >= 1: the shape (larger n: longer rest at
// exhale, sharper inhale), phi: phase [rad]. z0 is the exhale position (cos = 0).
struct LujanParameters {
  double z0 = 0;
  double amplitude = 0.012;   // b [m]
  double period = 4;          // T [s]
  int n = 2;
  double phase = 1.5707963267948966;  // phi [rad]; pi/2: t = 0 is at exhale (z = z0)
};
double lujan_position(double t, const LujanParameters& p);
// The mean of z over a period: z0 - b C(2n, n) / 4^n (the mean of cos^(2n)).
double lujan_mean(const LujanParameters& p);

// One breathing cycle's deviation from the nominal one (cycle-to-cycle variability).
struct BreathingCycle {
  double period_scale = 1;     // this cycle lasts period_scale * T
  double amplitude_scale = 1;  // its b (and rotation amplitude) is amplitude_scale times nominal
};

// Breathing: a translation along `direction` by z(t) of the Lujan model, and a rotation about
// `rotation_axis` (through the object origin, rest frame) by rotation_amplitude * w(t), with
// w = cos^(2n)(...) in [0, 1] (the rotation is in phase with the translation: 0 at exhale).
// Cycles run from one exhale (cos = 0) to the next, so that a cycle's own period and amplitude
// change the motion continuously (its velocity too, for n >= 1). cycles[j] is the j-th cycle from
// t = 0 (the first one partial when t = 0 is not at exhale); cycles past the list are nominal.
struct BreathingMotion {
  LujanParameters lujan;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();      // unit, object rest frame
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::UnitX();  // unit, object rest frame
  double rotation_amplitude = 0;                             // rad, peak to peak
  std::vector<BreathingCycle> cycles;
  // w(t) in [0, 1] and the amplitude scale of the cycle t falls in.
  void weight(double t, double& w, double& amplitude_scale) const;
  Eigen::Isometry3d displacement(double t) const;
};

// A constant body twist (rest frame): M(t) = exp([xi] t).
struct DriftMotion {
  Vector6d twist = Vector6d::Zero();
  Eigen::Isometry3d displacement(double t) const { return twist_exp(twist, t); }
};

// Poses at strictly increasing times, interpolated on SE(3) along the geodesic between knots:
// M(t) = X_i exp(u log(X_i^-1 X_(i+1))), u = (t - t_i) / (t_(i+1) - t_i); held before the first
// knot and after the last. Exact at the knots, continuous in t.
struct TrajectoryMotion {
  std::vector<double> times;              // s, strictly increasing, at least one
  std::vector<Eigen::Isometry3d> poses;   // displacements at those times
  Eigen::Isometry3d displacement(double t) const;
};

// The twist that carries `a` to `b` in unit time: log(a^-1 b), and the pose a fraction u of the
// way, a exp(u log(a^-1 b)): SE(3) geodesic interpolation.
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double u);

}  // namespace usvs::servo
