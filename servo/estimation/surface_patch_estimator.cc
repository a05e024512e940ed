#include "servo/estimation/surface_patch_estimator.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace usvs::servo {

namespace {

Eigen::Vector3d in_base(const Eigen::Vector2d& p_S, const Eigen::Isometry3d& X_BS) {
  return X_BS.linear().leftCols<2>() * p_S + X_BS.translation();
}

}  // namespace

SurfacePatchEstimator::SurfacePatchEstimator(const SurfacePatchSettings& settings) : settings_(settings) {}

std::size_t SurfacePatchEstimator::KeyHash::operator()(const Key& key) const {
  // splitmix64's finaliser over the three coordinates in turn.
  std::uint64_t h = 0x9e3779b97f4a7c15ull;
  for (const std::int64_t v : {key.i, key.j, key.k}) {
    h ^= static_cast<std::uint64_t>(v) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
    h ^= h >> 31;
  }
  return static_cast<std::size_t>(h);
}

SurfacePatchEstimator::Key SurfacePatchEstimator::key(const Eigen::Vector3d& p, double cell) {
  return {static_cast<std::int64_t>(std::floor(p.x() / cell)), static_cast<std::int64_t>(std::floor(p.y() / cell)),
          static_cast<std::int64_t>(std::floor(p.z() / cell))};
}

int SurfacePatchEstimator::add(const Section& section, const Eigen::Isometry3d& X_BS) {
  int added = 0;
  for (const Contour& contour : section) {
    const size_t n = contour.points.size();
    for (size_t k = 0; k < n; ++k) {
      // Vertex k joins segments k - 1 and k: it is on the surface unless both lie on the border.
      if (contour.border_segment(k) && contour.border_segment((k + n - 1) % n)) continue;
      const Eigen::Vector3d p = in_base(contour.points[k], X_BS);
      if (!occupied_.insert(key(p, settings_.spacing)).second) continue;
      cells_[key(p, settings_.radius)].push_back(p);
      ++added;
    }
  }
  stored_ += added;
  revision_ += added > 0;
  return added;
}

void SurfacePatchEstimator::gather(const Eigen::Vector3d& P, Neighbourhood& around) const {
  const double r = settings_.radius;
  const Key cell = key(P, r);
  if (around.filled && around.cell == cell) return;
  around.cell = cell;
  around.filled = true;
  around.origin = r * Eigen::Vector3d(static_cast<double>(cell.i), static_cast<double>(cell.j), static_cast<double>(cell.k));
  around.points.clear();
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k) {
        const auto found = cells_.find(Key{cell.i + i, cell.j + j, cell.k + k});
        if (found == cells_.end()) continue;
        for (const Eigen::Vector3d& Q : found->second) around.points.push_back((Q - around.origin).cast<float>());
      }
}

std::optional<double> SurfacePatchEstimator::slope(const Eigen::Vector3d& P, const Eigen::Vector3d& t,
                                                   const Eigen::Vector3d& m, const Eigen::Vector3d& z,
                                                   Neighbourhood& around) const {
  gather(P, around);
  const float r2 = static_cast<float>(settings_.radius * settings_.radius);
  const Eigen::Vector3f p = (P - around.origin).cast<float>();
  const Eigen::Vector3f tf = t.cast<float>(), mf = m.cast<float>(), zf = z.cast<float>();
  // Weighted normal equations of h = s v + c1 u^2 + c2 u v + c3 v^2 over the neighbours: the ten
  // sums of the symmetric 4 x 4 and the four of the right side, in double (thousands of small terms).
  double Svv = 0, Svuu = 0, Svuv = 0, Svvv = 0, Suuuu = 0, Suuuv = 0, Suuvv = 0, Suvvv = 0, Svvvv = 0;
  double bv = 0, buu = 0, buv = 0, bvv = 0;
  for (const Eigen::Vector3f& q : around.points) {
    const Eigen::Vector3f d = q - p;
    const float d2 = d.squaredNorm();
    if (d2 >= r2) continue;
    const float a = 1 - d2 / r2;
    const double w = a * a;
    const double u = d.dot(tf), v = d.dot(zf), h = d.dot(mf);
    const double wv = w * v, wu = w * u, uu = u * u, uv = u * v, vv = v * v;
    Svv += wv * v, Svuu += wv * uu, Svuv += wv * uv, Svvv += wv * vv;
    Suuuu += wu * u * uu, Suuuv += wu * u * uv, Suuvv += wu * u * vv, Suvvv += wu * v * vv, Svvvv += wv * v * vv;
    bv += wv * h, buu += w * uu * h, buv += w * uv * h, bvv += w * vv * h;
  }
  // phi = (v, u^2, u v, v^2): A = sum w phi phi^T, b = sum w h phi.
  Eigen::Matrix4d A;
  A << Svv, Svuu, Svuv, Svvv,  //
      Svuu, Suuuu, Suuuv, Suuvv,  //
      Svuv, Suuuv, Suuvv, Suvvv,  //
      Svvv, Suuvv, Suvvv, Svvvv;
  const Eigen::Vector4d b(bv, buu, buv, bvv);
  // The slope needs points off the image plane: at least the weight of one point a storage
  // spacing away from it.
  if (A(0, 0) < settings_.spacing * settings_.spacing) return std::nullopt;
  // A light ridge on the curvatures: with the band on one side of P, or along one line, a
  // curvature term the points cannot separate from the slope stays small instead of free.
  const double ridge = 1e-6 * (A(1, 1) + A(2, 2) + A(3, 3)) + 1e-30;
  for (int q = 1; q < 4; ++q) A(q, q) += ridge;
  const Eigen::Vector4d x = A.ldlt().solve(b);
  if (!std::isfinite(x[0])) return std::nullopt;
  return x[0];
}

Section SurfacePatchEstimator::with_normals(Section section, const Eigen::Isometry3d& X_BS) const {
  const Eigen::Matrix3d& R_BS = X_BS.linear();
  const double step = 0.25 * settings_.radius;
  Neighbourhood around;
  for (Contour& contour : section) {
    const size_t n = contour.points.size();
    contour.normals.resize(n, Eigen::Vector3d::Zero());
    // Arc length at each segment's midpoint; the slope at segments `step` apart (border segments
    // have none), then at every other segment by linear interpolation along the arc between the
    // fitted segments around it (cyclically).
    std::vector<double> arc(n);
    std::vector<Eigen::Vector3d> in_plane_normal(n);
    double length = 0;
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d d = contour.points[(k + 1) % n] - contour.points[k];
      arc[k] = length + 0.5 * d.norm();
      length += d.norm();
      in_plane_normal[k] = d.squaredNorm() > 0 ? Eigen::Vector3d(-d.y(), d.x(), 0).normalized() : Eigen::Vector3d::Zero();
    }
    // A zero-length segment takes the direction of the nearest one before it (cyclically): it adds
    // nothing to the integrals, but a zero normal would count as a surface tangent to the image.
    for (size_t pass = 0; pass < 2; ++pass)
      for (size_t k = 0; k < n; ++k)
        if (in_plane_normal[k].squaredNorm() == 0) in_plane_normal[k] = in_plane_normal[(k + n - 1) % n];
    std::vector<size_t> fitted;
    std::vector<double> fitted_slope;
    double last = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < n; ++k) {
      if (contour.border_segment(k) || in_plane_normal[k].squaredNorm() == 0 || arc[k] - last < step) continue;
      const Eigen::Vector2d mid = 0.5 * (contour.points[k] + contour.points[(k + 1) % n]);
      const Eigen::Vector3d m_S = in_plane_normal[k];
      const Eigen::Vector3d t_S(m_S.y(), -m_S.x(), 0);
      fitted.push_back(k);
      fitted_slope.push_back(slope(in_base(mid, X_BS), R_BS * t_S, R_BS * m_S, R_BS.col(2), around).value_or(0.0));
      last = arc[k];
    }
    if (fitted.empty()) continue;
    // Walk the segments with the fitted pair (a, b) around each: arc distances taken forward.
    size_t next = 0;  // the first fitted index at or after k
    for (size_t k = 0; k < n; ++k) {
      if (contour.border_segment(k) || in_plane_normal[k].squaredNorm() == 0) continue;
      while (next < fitted.size() && fitted[next] < k) ++next;
      const size_t b = next % fitted.size();
      const size_t a = (next + fitted.size() - 1) % fitted.size();
      double s = fitted_slope[b];
      if (fitted[b] != k && a != b) {
        const double span = std::fmod(arc[fitted[b]] - arc[fitted[a]] + 2 * length, length);
        const double along = std::fmod(arc[k] - arc[fitted[a]] + 2 * length, length);
        s = span > 0 ? fitted_slope[a] + (fitted_slope[b] - fitted_slope[a]) * along / span : fitted_slope[b];
      }
      contour.normals[k] = (in_plane_normal[k] - s * Eigen::Vector3d::UnitZ()).normalized();
    }
  }
  return section;
}

}  // namespace usvs::servo
