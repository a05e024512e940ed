// A model-free surface normal from the surface points the probe has seen: an alternative to the
// paper's curve per polar angle (section IV, normal_estimator.h), selected by estimator.method.
//
// Every image's contour points, placed in a fixed frame {B} by the robot's odometry, sample the
// object's surface along the planes the probe swept. At a contour point P of the current image,
// with its in-plane tangent t (from the image), the normal n is orthogonal to t and has one
// unknown left, its tilt out of the image plane (eq. 41: n = d_i x d_t, d_t the unknown). The
// stored points Q near P give it. In the frame (t, m, z) at P, m = z x t the in-plane normal and z
// the image plane's normal, the surface near P is the height field
//   h = s v + c1 u^2 + c2 u v + c3 v^2,   u = (Q - P).t,  v = (Q - P).z,  h = (Q - P).m,
// which passes through P with t as its tangent; a weighted least-squares fit over the points within
// `radius` gives the slope s, and the surface's tangent along z is z + s m, so
//   n = m - s z   (orthogonal to t and to z + s m).
// The quadratic terms take the surface's curvature, so a band swept on one side of P does not tilt
// the estimate. Where nothing was seen off the image plane near P (no spread in v), the slope is
// unknown and the normal is the in-plane one (s = 0), as the curve estimator starts from a
// straight line along the initial frame's z.
//
// It needs nothing the paper's estimator does not, and drops the correspondence of points by polar
// angle from image to image (each angle's curve through successive images is the paper's
// regressor): any contour (the exact cut's polygon, every component, a clipped section)
// and any probe motion feed the same memory, and a normal comes from the surface seen around it,
// not from a parabola extrapolated along the move-away's depth.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "servo/section.h"

namespace usvs::servo {

struct SurfacePatchSettings {
  double radius = 3e-3;   // neighbourhood of a normal's fit [m]
  double spacing = 3e-4;  // one point per voxel of this size: a point whose voxel holds one is not stored [m]
};

class SurfacePatchEstimator {
 public:
  explicit SurfacePatchEstimator(const SurfacePatchSettings& settings = {});

  // Stores the surface points of an image taken at odometry pose X_BS: every contour vertex with
  // at least one segment that is not on the image's border (a clipped section's border is the
  // view's, not the object's). Returns the number of points stored.
  int add(const Section& section, const Eigen::Isometry3d& X_BS);
  // `section` with every segment's normal, m_k - s z from the segment's own in-plane normal m_k and
  // the slope s fitted at segments a quarter of the radius of arc length apart, linearly
  // interpolated along the contour in between: the slope varies over the surface's scale, not the
  // mesh's, so a fine CT mesh's many short segments cost no more fits than a coarse one's. Border
  // segments keep their normals (they enter the moments, not their rates); a zero-length segment (a
  // mesh vertex on the plane, a clip at a vertex) takes its neighbour's direction.
  Section with_normals(Section section, const Eigen::Isometry3d& X_BS) const;

  std::size_t size() const { return stored_; }
  // Changes whenever a point is stored: with_normals() of a fixed section and pose is the same
  // until it changes.
  std::uint64_t revision() const { return revision_; }

 private:
  // A cell of a regular grid: integer coordinates, hashed, compared exactly (no aliasing far from
  // the origin or at a fine spacing).
  struct Key {
    std::int64_t i = 0, j = 0, k = 0;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& key) const;
  };
  static Key key(const Eigen::Vector3d& p, double cell);
  // The stored points of the 27 cells around one cell, relative to that cell's corner (floats: a
  // contiguous copy that a contour's successive fits reuse while they stay in the cell).
  struct Neighbourhood {
    Key cell;
    bool filled = false;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3f> points;
  };
  void gather(const Eigen::Vector3d& P, Neighbourhood& around) const;
  // The slope s of the height field at P (base frame) with in-plane tangent t, in-plane normal m and
  // plane normal z (unit, base frame); none where the points do not determine it.
  std::optional<double> slope(const Eigen::Vector3d& P, const Eigen::Vector3d& t, const Eigen::Vector3d& m,
                              const Eigen::Vector3d& z, Neighbourhood& around) const;

  SurfacePatchSettings settings_;
  std::unordered_set<Key, KeyHash> occupied_;                             // voxels of `spacing` holding a point
  std::unordered_map<Key, std::vector<Eigen::Vector3d>, KeyHash> cells_;  // points by cell of `radius`
  std::size_t stored_ = 0;
  std::uint64_t revision_ = 0;
};

}  // namespace usvs::servo
