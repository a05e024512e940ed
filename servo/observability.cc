#include "servo/observability.h"

#include <Eigen/SVD>
#include <Eigen/QR>
#include <array>
#include <cmath>

#include "servo/interaction.h"

namespace usvs::servo {

namespace {

// The rank and row-space projector of rows already scaled (rotation columns over rho) and made
// unit (zero rows add zero singular values and nothing to the row space). Fixed-size 6 x 6 or
// dynamic n x 6: the same steps.
template <class Rows>
Observability observability_of_scaled(const Rows& A, double rotation_length, double relative_tolerance) {
  Observability o;
  o.rotation_length = rotation_length;
  if (A.rows() == 0) return o;
  const Eigen::JacobiSVD<Rows> svd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singularValues();
  if (!(sigma[0] > 0)) return o;
  for (int k = 0; k < sigma.size(); ++k)
    if (sigma[k] > relative_tolerance * sigma[0]) ++o.rank;
  const auto V = svd.matrixV().leftCols(o.rank);
  o.projector = V * V.transpose();
  return o;
}

// Each row made unit: the row space does not change, but the rank decision must not depend on
// the features' units (a near-circular section makes phi1 and phi2 hundreds, their rows thousands
// of times longer than those of xg and yg, and would read as rank-deficient).
template <class Rows>
void make_rows_unit(Rows& A) {
  for (int k = 0; k < A.rows(); ++k) {
    const double norm = A.row(k).norm();
    if (!(norm > 0)) A.row(k).setZero();
    else A.row(k) /= norm;
  }
}

}  // namespace

Observability observability(const Matrix6d& L, const FeatureMask& mask, double rotation_length,
                            double relative_tolerance) {
  // Unselected rows zeroed: they add zero singular values and nothing to the row space.
  Matrix6d A = scale_rotation_columns(L, rotation_length);
  for (int k = 0; k < kFeatureCount; ++k)
    if (!mask[k]) A.row(k).setZero();
  make_rows_unit(A);
  return observability_of_scaled(A, rotation_length, relative_tolerance);
}

Observability observability_of_rows(const Eigen::MatrixXd& rows, double rotation_length, double relative_tolerance) {
  Eigen::MatrixXd A = rows;
  A.rightCols<3>() *= 1.0 / rotation_length;  // as scale_rotation_columns
  make_rows_unit(A);
  return observability_of_scaled(A, rotation_length, relative_tolerance);
}

ObservableError observable_part(const Observability& o, const Vector6d& body_twist) {
  Vector6d scaled = body_twist;
  scaled.tail<3>() *= o.rotation_length;
  Vector6d projected = o.projector * scaled;
  projected.tail<3>() /= o.rotation_length;
  ObservableError e;
  e.twist = projected;
  e.position = projected.head<3>().norm();
  e.rotation = projected.tail<3>().norm();
  return e;
}

ObservableError observable_pose_error(const Observability& o, const Eigen::Isometry3d& reached,
                                      const Eigen::Isometry3d& target) {
  return observable_part(o, twist_log(target.inverse() * reached));
}

namespace {

// G_ab = sum over the contours of the closed integral of f_a f_b dl, f_a = x^i y^j of moment a
// (moments.h order), by 4-point Gauss-Legendre on every segment: f_a f_b has degree <= 6 along a
// straight segment, and the rule is exact to degree 7.
Eigen::Matrix<double, kMomentCount, kMomentCount> boundary_gram(const Section& section) {
  static constexpr std::array<double, 4> kNodes = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                                   0.8611363115940526};
  static constexpr std::array<double, 4> kWeights = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                                     0.3478548451374538};
  Eigen::Matrix<double, kMomentCount, kMomentCount> G = Eigen::Matrix<double, kMomentCount, kMomentCount>::Zero();
  Eigen::Matrix<double, kMomentCount, 1> f;
  for (const Contour& contour : section) {
    const size_t n = contour.points.size();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a = contour.points[k];
      const Eigen::Vector2d& b = contour.points[(k + 1) % n];
      const double half_length = 0.5 * (b - a).norm();
      for (int q = 0; q < 4; ++q) {
        const Eigen::Vector2d p = 0.5 * (a + b) + 0.5 * kNodes[q] * (b - a);
        for (int order = 0; order <= 3; ++order)
          for (int j = 0; j <= order; ++j)
            f[moment_index(order - j, j)] = std::pow(p.x(), order - j) * std::pow(p.y(), j);
        G.noalias() += kWeights[q] * half_length * f * f.transpose();
      }
    }
  }
  return G;
}

constexpr int kStackedRows = kFeatureCount + kRedundantCount;
using StackedRows = Eigen::Matrix<double, kStackedRows, 6>;
using StackedVector = Eigen::Matrix<double, kStackedRows, 1>;
using StackedCovariance = Eigen::Matrix<double, kStackedRows, kStackedRows>;

// The covariance of xi = -(W L)^+ W e for stacked errors of covariance C: rows of weight 0 are
// not driving (their columns of the map are zero). For six features or fewer without redundant
// rows, any positive weights give L^+ (for full row rank, (W L)^+ W = L^T (L L^T)^-1).
Matrix6d weighted_equilibrium_covariance(const StackedRows& L, const StackedVector& weights,
                                         const StackedCovariance& C) {
  const StackedRows A = weights.asDiagonal() * L;
  const Eigen::Matrix<double, 6, kStackedRows> map = A.completeOrthogonalDecomposition().pseudoInverse() *
                                                     weights.asDiagonal();
  return map * C * map.transpose();
}

}  // namespace

PoseSpread pose_spread(const Matrix6d& pose_covariance) {
  return {std::sqrt(pose_covariance.topLeftCorner<3, 3>().trace()),
          std::sqrt(pose_covariance.bottomRightCorner<3, 3>().trace())};
}

Matrix6d equilibrium_pose_covariance(const Matrix6d& L, const FeatureMask& mask, const Matrix6d& feature_covariance) {
  StackedRows rows = StackedRows::Zero();
  StackedVector weights = StackedVector::Zero();
  StackedCovariance C = StackedCovariance::Zero();
  rows.topRows<kFeatureCount>() = L;
  C.topLeftCorner<kFeatureCount, kFeatureCount>() = feature_covariance;
  for (int k = 0; k < kFeatureCount; ++k) weights[k] = mask[k] ? 1.0 : 0.0;
  return weighted_equilibrium_covariance(rows, weights, C);
}

ContourErrorEffect contour_error_effect(const Section& section, const SectionMeasurement& truth, const FeatureMask& mask,
                                        double sigma, double correlation_length, const RedundantRows* redundant) {
  ContourErrorEffect e;
  const bool stacked = redundant != nullptr && redundant->mask.any();
  if (!truth.features.defined(mask) || (stacked && !truth.redundant.defined)) return e;
  e.defined = true;
  const Eigen::Matrix<double, kMomentCount, kMomentCount> moment_covariance =
      sigma * sigma * correlation_length * boundary_gram(section);
  Eigen::Matrix<double, kStackedRows, kMomentCount> ds_dm = Eigen::Matrix<double, kStackedRows, kMomentCount>::Zero();
  ds_dm.topRows<kFeatureCount>() = truth.features.ds_dm;
  StackedRows rows = StackedRows::Zero();
  StackedVector weights = StackedVector::Zero();
  rows.topRows<kFeatureCount>() = truth.L;
  for (int k = 0; k < kFeatureCount; ++k)
    if (mask[k]) weights[k] = stacked ? redundant->feature_weights[k] : 1.0;
  if (stacked) {
    ds_dm.bottomRows<kRedundantCount>() = truth.redundant.ds_dm;
    rows.bottomRows<kRedundantCount>() = truth.L_redundant;
    for (int k = 0; k < kRedundantCount; ++k)
      if (redundant->mask[k]) weights[kFeatureCount + k] = redundant->weights[k];
  }
  const StackedCovariance C = ds_dm * moment_covariance * ds_dm.transpose();
  e.feature_covariance = C.topLeftCorner<kFeatureCount, kFeatureCount>();
  e.pose_covariance = weighted_equilibrium_covariance(rows, weights, C);
  e.spread = pose_spread(e.pose_covariance);
  return e;
}

}  // namespace usvs::servo
