#include "sim/imaging/slicer.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cmath>
#include <numbers>
#include <random>

#include "servo/measurement.h"
#include "servo/observability.h"
#include "servo/se3.h"
#include "sim/imaging/section_components.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

using servo::Vector6d;

Eigen::Isometry3d pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  return servo::pose_from_vector((Vector6d() << tx, ty, tz, rx, ry, rz).finished());
}

TEST(Slicer, EllipsoidAreaConvergesToTheEllipse) {
  const double a = 0.01, b = 0.025, c = 0.04, z0 = 0.013;
  const double exact = std::numbers::pi * a * b * (1 - z0 * z0 / (c * c));
  double previous_error = 1;
  for (int subdivisions : {3, 4, 5, 6}) {
    const SlicingMesh mesh(make_ellipsoid(a, b, c, subdivisions), "ellipsoid");
    const MeshSlicer slicer(mesh);
    const PlaneSection s = slicer.slice(pose(0, 0, z0, 0, 0, 0));
    ASSERT_EQ(s.contours.size(), 1u);
    const double error = std::abs(servo::compute_moments(s.contours).m[0] - exact) / exact;
    EXPECT_LT(error, 0.6 * previous_error) << subdivisions << " subdivisions";
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-3);
}

TEST(Slicer, ContoursAreClosedCounterClockwiseAndOnTheirFaces) {
  const SlicingMesh mesh(make_kidney(4), "kidney");
  const MeshSlicer slicer(mesh);
  const Eigen::Isometry3d X = pose(0.003, -0.002, 0.001, 0.2, -0.3, 0.5);
  const PlaneSection s = slicer.slice(X);
  ASSERT_EQ(s.contours.size(), 1u);
  EXPECT_GT(servo::signed_area(s.contours[0]), 0);
  const auto& pts = s.contours[0].points;
  for (size_t k = 0; k < pts.size(); ++k) {
    // Both ends of segment k lie on the plane of face k.
    const int f = s.faces[0][k];
    const Eigen::Vector3d n = mesh.face_normal(f);
    const Eigen::Vector3d v0 = mesh.vertices()[mesh.faces()[f][0]];
    for (const auto& p : {pts[k], pts[(k + 1) % pts.size()]}) {
      const Eigen::Vector3d p_O = X * Eigen::Vector3d(p.x(), p.y(), 0);
      EXPECT_NEAR(n.dot(p_O - v0), 0, 1e-12);
    }
    // The stored normal is the face normal in the probe frame.
    EXPECT_LT((s.contours[0].normals[k] - X.linear().transpose() * n).norm(), 1e-12);
  }
}

TEST(Slicer, ComponentsAndHoles) {
  // A hollow shell: an outer sphere and an inward-facing inner one. The section is an annulus:
  // an outer counter-clockwise contour and a clockwise hole.
  TriangleMesh shell = make_sphere(0.02, 4);
  const TriangleMesh inner = make_sphere(0.01, 4);
  const int offset = static_cast<int>(shell.vertices.size());
  for (const auto& v : inner.vertices) shell.vertices.push_back(v);
  for (const auto& f : inner.faces) shell.faces.push_back({f[0] + offset, f[2] + offset, f[1] + offset});
  const SlicingMesh mesh(shell, "shell");
  const MeshSlicer slicer(mesh);
  const PlaneSection s = slicer.slice(pose(0, 0, 0.002, 0, 0, 0));
  ASSERT_EQ(s.contours.size(), 2u);
  const double a0 = servo::signed_area(s.contours[0]), a1 = servo::signed_area(s.contours[1]);
  EXPECT_LT(a0 * a1, 0);  // one of each orientation
  const double expected = std::numbers::pi * ((0.02 * 0.02 - 0.002 * 0.002) - (0.01 * 0.01 - 0.002 * 0.002));
  EXPECT_NEAR(servo::compute_moments(s.contours).m[0], expected, 0.01 * expected);

  // Two separate spheres: two counter-clockwise components.
  TriangleMesh pair = make_sphere(0.01, 3);
  const TriangleMesh second = make_sphere(0.01, 3);
  const int base = static_cast<int>(pair.vertices.size());
  for (const auto& v : second.vertices) pair.vertices.push_back(v + Eigen::Vector3d(0.03, 0, 0));
  for (const auto& f : second.faces) pair.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  const SlicingMesh two(pair, "two spheres");
  const PlaneSection t = MeshSlicer(two).slice(pose(0, 0, 0.001, 0, 0, 0));
  ASSERT_EQ(t.contours.size(), 2u);
  EXPECT_GT(servo::signed_area(t.contours[0]), 0);
  EXPECT_GT(servo::signed_area(t.contours[1]), 0);
}

// Another component in the field of view, off the tracked contours: found when its crossing is
// inside the view, not when it lies beyond the view's edge or the plane misses it.
TEST(Slicer, CrossesElsewhereInViewFindsAnotherComponentInTheImageOnly) {
  TriangleMesh pair = make_sphere(0.01, 3);
  const TriangleMesh second = make_sphere(0.005, 3);
  const int base = static_cast<int>(pair.vertices.size());
  for (const auto& v : second.vertices) pair.vertices.push_back(v + Eigen::Vector3d(0.03, 0.06, 0));
  for (const auto& f : second.faces) pair.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  const SlicingMesh mesh(pair, "two spheres");
  const MeshSlicer slicer(mesh);
  const ProbeGeometry probe{.width = 0.08, .depth = 0.12};
  // Probe frame = object frame moved 6 cm up: the big sphere at depth 6 cm, the small one 3 cm
  // to its side at depth 12 cm (on the view's bottom edge: half of it in view).
  const auto at = [](double z) { return pose(0, -0.06, z, 0, 0, 0); };
  for (const double z : {0.0, 0.003, 0.0049, 0.0051, 0.008}) {
    const PlaneSection whole = slicer.slice(at(z));
    // The big sphere's contour alone, as a tracked walk would give it.
    PlaneSection big;
    for (size_t c = 0; c < whole.contours.size(); ++c)
      if (whole.contours[c].points[0].x() < 0.015) big.contours.push_back(whole.contours[c]), big.faces.push_back(whole.faces[c]);
    ASSERT_EQ(big.contours.size(), 1u) << z;
    const bool small_cut = std::abs(z) < 0.005;
    EXPECT_EQ(whole.contours.size(), small_cut ? 2u : 1u) << z;
    EXPECT_EQ(slicer.crosses_elsewhere_in_view(at(z), big, probe), small_cut) << z;
    EXPECT_FALSE(slicer.crosses_elsewhere_in_view(at(z), whole, probe)) << z;
    // A view 4.5 cm wide ends 2.5 mm short of the small sphere.
    EXPECT_FALSE(slicer.crosses_elsewhere_in_view(at(z), big, {.width = 0.045, .depth = 0.12})) << z;
    // The whole section's faces, marked by the call before last, are no longer counted as known.
    EXPECT_EQ(slicer.crosses_elsewhere_in_view(at(z), big, probe), small_cut) << z;
  }
}

// A sphere of 1 cm at the origin and one of 5 mm at `at`: the small one's faces come after
// `small_first_face`.
struct TwoSpheres {
  TriangleMesh mesh;
  int small_first_face = 0;
  double small_top = -1;  // the small sphere's highest vertex, z
};
TwoSpheres two_spheres(const Eigen::Vector3d& at) {
  TwoSpheres out{make_sphere(0.01, 3)};
  const TriangleMesh second = make_sphere(0.005, 3);
  const int base = static_cast<int>(out.mesh.vertices.size());
  out.small_first_face = static_cast<int>(out.mesh.faces.size());
  for (const auto& v : second.vertices) {
    out.mesh.vertices.push_back(v + at);
    out.small_top = std::max(out.small_top, (v + at).z());
  }
  for (const auto& f : second.faces) out.mesh.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  return out;
}

// Asks the tree and a NearbyFaces whether anything but the big sphere's section shows, pose after
// pose, and expects the same answer every time.
struct LookBothWays {
  NearbyFaces nearby;
  int found = 0, images = 0;
  void operator()(const MeshSlicer& slicer, int small_first_face, const Eigen::Isometry3d& X, const ProbeGeometry& probe) {
    const PlaneSection whole = slicer.slice(X);
    PlaneSection big;  // as a tracked walk of the big sphere would give it
    for (size_t c = 0; c < whole.contours.size(); ++c)
      if (whole.faces[c][0] < small_first_face) big.contours.push_back(whole.contours[c]), big.faces.push_back(whole.faces[c]);
    const bool expected = slicer.crosses_elsewhere_in_view(X, big, probe);
    ASSERT_EQ(slicer.crosses_elsewhere_in_view(X, big, probe, nearby), expected)
        << "image " << images << " at " << X.translation().transpose();
    found += expected;
    ++images;
  }
};

const ProbeGeometry kProbe{.width = 0.08, .depth = 0.12};

// Down through the small sphere (its section born at its pole) in 20 um steps, with a slow sway
// of the view sideways (its edge crossing the small sphere) and of its tilt; then up to the pole in
// 10 um steps, the last three 1e-12 m apart; then jumps (answered from the tree).
TEST(Slicer, NearbyFacesAnswerAsTheTreeAlongASweep) {
  const TwoSpheres spheres = two_spheres({0.03, 0.06, 0});
  const SlicingMesh mesh(spheres.mesh, "two spheres");
  const MeshSlicer slicer(mesh);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k <= 600; ++k) {
    const double z = 0.008 - 0.016 * k / 600.0, sway = std::sin(0.02 * k);
    poses.push_back(pose(0.012 * sway, -0.06, z, 0.01 * sway, 0, 0.02 * sway));
  }
  for (int k = 30; k >= 1; --k) poses.push_back(pose(0, -0.05, spheres.small_top - 1e-5 * k, 0, 0, 0));
  for (const double dz : {-1e-12, 0.0, 1e-12}) poses.push_back(pose(0, -0.05, spheres.small_top + dz, 0, 0, 0));
  for (const double z : {0.0, 0.007, -0.002, 0.0045}) poses.push_back(pose(0.005, -0.06, z, 0, 0, 0));
  LookBothWays look;
  for (const auto& X : poses) {
    look(slicer, spheres.small_first_face, X, kProbe);
    if (HasFatalFailure()) return;
  }
  const long images = static_cast<long>(poses.size());
  EXPECT_GT(look.found, 50);
  EXPECT_LT(look.found, images - 50);
  EXPECT_GT(look.nearby.images_from_faces(), images * 9 / 10);
  EXPECT_GT(look.nearby.images_from_tree(), 2);
  EXPECT_GT(look.nearby.gathers(), 2);
  EXPECT_GT(look.nearby.images_pruned(), 0);
  EXPECT_EQ(look.nearby.images_from_faces() + look.nearby.images_from_tree(), images);
}

// Each bound of the gathered region decides: a plane moving only along its normal, and the view
// sliding in depth (its bottom and top edges across the small sphere) and sideways, each from 16
// offsets of its step, so that the region is left at every fraction of the reach.
TEST(Slicer, NearbyFacesAnswerAsTheTreeAsTheViewSlides) {
  const TwoSpheres spheres = two_spheres({0.03, 0.06, 0});
  const SlicingMesh mesh(spheres.mesh, "two spheres");
  const MeshSlicer slicer(mesh);
  const double step = slicer.nearby_reach() / NearbyFaces::kImagesPerGather;
  LookBothWays look;
  long from_faces = 0;
  const auto run = [&](const auto& pose_at, int count) {
    look.nearby.clear();
    for (int k = 0; k < count && !HasFatalFailure(); ++k) look(slicer, spheres.small_first_face, pose_at(k), kProbe);
    from_faces += look.nearby.images_from_faces();
  };
  run([&](int k) { return pose(0, -0.06, 0.008 - 0.4 * step * k, 0, 0, 0); }, 160);
  for (int phase = 0; phase < 16 && !HasFatalFailure(); ++phase) {
    const double offset = phase * step / 16;
    // The bottom edge (depth 12 cm) and the top edge (depth 0) across the small sphere.
    run([&](int k) { return pose(0, -0.075 + offset + 0.5 * step * k, 0.002, 0, 0, 0); }, 160);
    run([&](int k) { return pose(0, 0.07 - offset - 0.5 * step * k, 0.002, 0, 0, 0); }, 160);
    // The side edge (4 cm off the axis) across it.
    run([&](int k) { return pose(-0.02 + offset + 0.5 * step * k, -0.06, 0.002, 0, 0, 0); }, 160);
  }
  EXPECT_GT(look.found, 500);
  EXPECT_LT(look.found, look.images - 500);
  EXPECT_GT(from_faces, look.images * 8 / 10);
}

// Still poses, the probe's view changing under them; and two slicers taking turns with one
// NearbyFaces (each asks its own mesh).
TEST(Slicer, NearbyFacesFollowTheProbeAndTheSlicer) {
  const TwoSpheres spheres = two_spheres({0.03, 0.06, 0}), others = two_spheres({-0.03, 0.06, 0.002});
  const SlicingMesh mesh(spheres.mesh, "two spheres"), other_mesh(others.mesh, "two other spheres");
  const MeshSlicer slicer(mesh), other(other_mesh);
  LookBothWays look;
  const Eigen::Isometry3d X = pose(0, -0.06, 0.002, 0, 0, 0);
  for (const ProbeGeometry probe : {ProbeGeometry{.width = 0.045, .depth = 0.12}, kProbe,
                                    ProbeGeometry{.width = 0.08, .depth = 0.105}, kProbe})
    for (int k = 0; k < 3 && !HasFatalFailure(); ++k) look(slicer, spheres.small_first_face, X, probe);
  EXPECT_EQ(look.found, 6);  // the small sphere in the 8 cm wide, 12 cm deep view only
  EXPECT_GT(look.nearby.images_pruned(), 6);
  for (int k = 0; k <= 100 && !HasFatalFailure(); ++k) {
    const bool turn = k % 7 == 6;
    look(turn ? other : slicer, turn ? others.small_first_face : spheres.small_first_face,
         pose(0, -0.06, 0.004 - 0.008 * k / 100.0, 0, 0, 0), kProbe);
  }
}

// Tilted planes 1e-12 m past the small sphere's highest vertex along their normal (only the faces
// around it straddle) or 1e-12 m short of it, approached in two slow steps: the float heights
// there are off by ~1e-9 m, so the slack decides.
TEST(Slicer, NearbyFacesAnswerAsTheTreeAtATouch) {
  const TwoSpheres spheres = two_spheres({0.025, 0.03, 0});
  const SlicingMesh mesh(spheres.mesh, "two spheres");
  const MeshSlicer slicer(mesh);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  LookBothWays look;
  int touches = 0;
  for (int trial = 0; trial < 300 && !HasFatalFailure(); ++trial) {
    const Eigen::Isometry3d X = pose(0.003 * u(rng), -0.06, 0, u(rng), u(rng), u(rng));
    const Eigen::Vector3d n = X.linear().col(2);
    Eigen::Vector3d top = spheres.mesh.vertices[spheres.mesh.faces[spheres.small_first_face][0]];
    for (int f = spheres.small_first_face; f < static_cast<int>(spheres.mesh.faces.size()); ++f)
      for (int vertex : spheres.mesh.faces[f])
        if (n.dot(spheres.mesh.vertices[vertex]) > n.dot(top)) top = spheres.mesh.vertices[vertex];
    const Eigen::Vector3d in_probe = X.inverse() * top;
    if (std::abs(in_probe.x()) > 0.035 || in_probe.y() < 0.005 || in_probe.y() > 0.115) continue;
    const double past = trial % 2 ? 1e-12 : -1e-12;
    for (const double lead : {2e-4, 5e-5, 0.0}) {
      Eigen::Isometry3d Y = X;
      Y.translation() += n * (n.dot(top - X.translation()) - past - lead);
      look(slicer, spheres.small_first_face, Y, kProbe);
    }
    ++touches;
  }
  EXPECT_GT(touches, 50);
  EXPECT_GT(look.found, 20);
  EXPECT_GT(look.nearby.images_from_faces(), look.images / 2);
}

TEST(Slicer, PlaneMissingTheObjectIsEmpty) {
  const SlicingMesh mesh(make_sphere(0.02, 3), "sphere");
  EXPECT_TRUE(MeshSlicer(mesh).slice(pose(0, 0, 0.021, 0, 0, 0)).empty());
}

TEST(Slicer, VertexOnThePlaneStillCloses) {
  // The icosphere's poles are vertices: a plane through one passes exactly through it.
  const SlicingMesh mesh(make_sphere(0.02, 3), "sphere");
  const MeshSlicer slicer(mesh);
  const Eigen::Vector3d v = mesh.vertices()[0];
  const PlaneSection s = slicer.slice(pose(0, 0, v.z(), 0, 0, 0));
  ASSERT_GE(s.contours.size(), 1u);
  EXPECT_GT(servo::compute_moments(s.contours).m[0], 0);
}

TEST(Slicer, TrackedSliceEqualsFullSliceAlongATrajectory) {
  const SlicingMesh mesh(make_kidney(5), "kidney");
  const MeshSlicer slicer(mesh);
  std::mt19937 rng(11);
  std::normal_distribution<double> step(0, 1);
  Eigen::Isometry3d X = pose(0.002, 0.001, 0.0, 0.3, 0.2, 0.1);
  PlaneSection previous = slicer.slice(X);
  for (int k = 0; k < 200; ++k) {
    Vector6d v;
    for (int i = 0; i < 3; ++i) v[i] = 4e-4 * step(rng), v[i + 3] = 0.01 * step(rng);
    X = X * servo::twist_exp(v, 1.0);
    const PlaneSection tracked = slicer.slice_near(X, previous.faces);
    const PlaneSection full = slicer.slice(X);
    ASSERT_EQ(tracked.contours.size(), full.contours.size()) << "step " << k;
    const servo::Moments mt = servo::compute_moments(tracked.contours);
    const servo::Moments mf = servo::compute_moments(full.contours);
    // Same faces, maybe another start point: the moments agree to rounding.
    for (int i = 0; i < servo::kMomentCount; ++i)
      EXPECT_NEAR(mt.m[i], mf.m[i], 1e-12 * std::abs(mf.m[0]) * std::pow(0.05, i > 0 ? 1 : 0)) << "step " << k;
    previous = tracked;
  }
}

TEST(Slicer, SphereRowsMatchEquation40) {
  // Sphere of radius R with centre (tx, ty, tz) in the probe frame: a = pi (R^2 - tz^2),
  // L_a = 2 pi tz [0 0 1 yg -xg 0], L_xg = [-1 0 0 0 -tz yg], L_yg = [0 -1 0 tz 0 -xg].
  const double R = 0.02;
  const SlicingMesh mesh(make_sphere(R, 6), "sphere");
  const MeshSlicer slicer(mesh);
  const Eigen::Vector3d centre_S(0.004, 0.05, 0.007);
  // Probe frame rotated arbitrarily about the sphere: X_OS maps probe to object coordinates.
  const Eigen::Matrix3d R_OS = servo::rotation_from_vector(Eigen::Vector3d(0.3, -0.4, 0.2));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_OS;
  X.translation() = -R_OS * centre_S;  // object origin (sphere centre) at centre_S in the probe frame
  const servo::SectionMeasurement m = servo::measure_section(slicer.slice(X).contours);
  const double tz = centre_S.z(), xg = m.features.s[servo::kXg], yg = m.features.s[servo::kYg];
  EXPECT_NEAR(xg, centre_S.x(), 2e-5);
  EXPECT_NEAR(yg, centre_S.y(), 2e-5);
  EXPECT_NEAR(m.integrals.moments.m[0], std::numbers::pi * (R * R - tz * tz), 2e-3 * R * R);
  // L_a from L_sqrt_a: d(sqrt a) = da / (2 sqrt a).
  const servo::Vector6d La = m.L.row(servo::kSqrtA).transpose() * 2 * m.features.s[servo::kSqrtA];
  const servo::Vector6d La_exact = 2 * std::numbers::pi * tz * (Vector6d() << 0, 0, 1, yg, -xg, 0).finished();
  EXPECT_LT((La - La_exact).norm(), 2e-2 * La_exact.norm()) << La.transpose() << "\n" << La_exact.transpose();
  const Vector6d Lx_exact = (Vector6d() << -1, 0, 0, 0, -tz, yg).finished();
  const Vector6d Ly_exact = (Vector6d() << 0, -1, 0, tz, 0, -xg).finished();
  EXPECT_LT((m.L.row(servo::kXg).transpose() - Lx_exact).norm(), 2e-3) << m.L.row(0);
  EXPECT_LT((m.L.row(servo::kYg).transpose() - Ly_exact).norm(), 2e-3) << m.L.row(1);
}

// Smallest distance from the plane of X to a vertex of a face the plane crosses.
double vertex_clearance(const SlicingMesh& mesh, const PlaneSection& s, const Eigen::Isometry3d& X) {
  double clearance = 1;
  for (const auto& faces : s.faces)
    for (int f : faces)
      for (int v : mesh.faces()[f])
        clearance = std::min(clearance, std::abs((X.inverse() * mesh.vertices()[v]).z()));
  return clearance;
}

// A section partly outside the field of view, clipped to it (sensing.partial_view clip): L of the
// clipped region (the border's pieces fixed in the image, servo/moments.h FixedEdgeIntegrals)
// against central differences of the clipped region's features. A 16 mm wide view clips the
// kidney's sections on both sides and at the transducer face (y = 0 runs through the object).
TEST(Slicer, ClippedSectionsInteractionMatchesFiniteDifferences) {
  const SlicingMesh mesh(make_kidney(4), "kidney");
  const MeshSlicer slicer(mesh);
  const ProbeGeometry view{.width = 0.016, .depth = 0.12};
  const auto clipped = [&](const Eigen::Isometry3d& X) { return clip_to_view(slicer.slice(X).contours, view); };
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> offset(-0.004, 0.004), angle(-0.4, 0.4);
  const double h = 1e-7;
  int checked = 0, fixed_edges = 0;
  for (int trial = 0; trial < 40 && checked < 10; ++trial) {
    const Eigen::Isometry3d X = pose(offset(rng), 0.003 + offset(rng), offset(rng), angle(rng), angle(rng), angle(rng));
    const PlaneSection s = slicer.slice(X);
    if (s.contours.size() != 1 || vertex_clearance(mesh, s, X) < 3 * h) continue;
    const servo::Section region = clipped(X);
    if (region.size() != 1) continue;
    const servo::SectionMeasurement m = servo::measure_section(region);
    if (!m.features.defined(servo::FeatureMask(servo::kAllFeatures))) continue;
    fixed_edges += m.integrals.fixed_edges.any;
    servo::Matrix6d fd;
    for (int k = 0; k < 6; ++k) {
      const Vector6d e = Vector6d::Unit(k);
      const auto plus = servo::compute_features(servo::compute_moments(clipped(X * servo::twist_exp(e, h))));
      const auto minus = servo::compute_features(servo::compute_moments(clipped(X * servo::twist_exp(e, -h))));
      fd.col(k) = servo::feature_error(plus.s, minus.s) / (2 * h);
    }
    for (int r = 0; r < 6; ++r) {
      const double rel = (m.L.row(r) - fd.row(r)).norm() / m.L.row(r).norm();
      EXPECT_LT(rel, 1e-4) << servo::kFeatureNames[r] << " at trial " << trial << "\nL  " << m.L.row(r)
                           << "\nFD " << fd.row(r);
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
  EXPECT_EQ(fixed_edges, checked);  // every checked section was clipped
}

TEST(SectionComponents, ClippingACircleKeepsItsSegmentInViewWithTheBorderFixed) {
  // A circle of radius 1 cm centred on the view's right edge: half of it in view.
  servo::Contour circle;
  for (int k = 0; k < 720; ++k) {
    const double t = 2 * std::numbers::pi * k / 720;
    circle.points.push_back(Eigen::Vector2d(0.04 + 0.01 * std::cos(t), 0.06 + 0.01 * std::sin(t)));
    circle.normals.push_back(Eigen::Vector3d(std::cos(t), std::sin(t), 0.3));
  }
  const servo::Section region = clip_to_view(servo::section_of(circle), {.width = 0.08, .depth = 0.12});
  ASSERT_EQ(region.size(), 1u);
  EXPECT_NEAR(servo::signed_area(region[0]), 0.5 * std::numbers::pi * 1e-4, 1e-4 * 1e-4);
  int border = 0;
  for (size_t k = 0; k < region[0].points.size(); ++k) {
    const bool on_border = region[0].border_segment(k);
    border += on_border;
    if (on_border) EXPECT_NEAR(region[0].points[k].x(), 0.04, 1e-12);
  }
  EXPECT_EQ(border, 1);  // one piece of the right edge closes it
  // Wholly outside: nothing; wholly inside: unchanged.
  servo::Contour far = circle;
  for (auto& p : far.points) p.x() += 0.1;
  EXPECT_TRUE(clip_to_view(servo::section_of(far), {.width = 0.08, .depth = 0.12}).empty());
  servo::Contour near = circle;
  for (auto& p : near.points) p.x() -= 0.04;
  EXPECT_EQ(clip_to_view(servo::section_of(near), {.width = 0.08, .depth = 0.12})[0].points, near.points);
}

class InteractionMatrix : public ::testing::TestWithParam<servo::FeatureSet> {};

TEST_P(InteractionMatrix, AnalyticMatchesFiniteDifferences) {
  // Central differences of the same feature function s = f(slice(X exp(h e_k))) under body
  // twists, on seeded random poses of the asymmetric mesh; relative row error <= 1e-4. For the
  // paper's shape invariants, the bounded ones and the eccentricity vector (servo/features.h).
  const servo::FeatureSet invariants = GetParam();
  const bool vector = invariants.orientation == servo::Orientation::eccentricity_vector;
  const SlicingMesh mesh(make_kidney(4), "kidney");
  const MeshSlicer slicer(mesh);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> offset(-0.004, 0.004), angle(-0.4, 0.4);
  const double h = 1e-7;
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < 10; ++trial) {
    const Eigen::Isometry3d X = pose(offset(rng), offset(rng), offset(rng), angle(rng), angle(rng), angle(rng));
    const PlaneSection s = slicer.slice(X);
    if (s.contours.size() != 1 || vertex_clearance(mesh, s, X) < 3 * h) continue;
    const servo::SectionMeasurement m = servo::measure_section(s.contours, invariants);
    if (!m.features.defined(servo::FeatureMask(servo::kAllFeatures))) continue;
    servo::Matrix6d fd;
    for (int k = 0; k < 6; ++k) {
      const Vector6d e = Vector6d::Unit(k);
      const auto plus =
          servo::compute_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, h)).contours), invariants);
      const auto minus =
          servo::compute_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, -h)).contours), invariants);
      fd.col(k) = servo::feature_error(plus.s, minus.s, invariants) / (2 * h);
    }
    for (int r = 0; r < 6; ++r) {
      const double rel = (m.L.row(r) - fd.row(r)).norm() / m.L.row(r).norm();
      EXPECT_LT(rel, 1e-4) << servo::feature_names(invariants)[r] << " at trial " << trial << "\nL  " << m.L.row(r)
                           << "\nFD " << fd.row(r);
    }
    // In-plane invariance: sqrt a, phi1, phi2 have zero (vx, vy, wz) columns. The eccentricity
    // vector does not move with an in-plane translation and turns at twice the section's rate:
    // d(e cos 2 alpha) = -2 ecc_sin d alpha, d(e sin 2 alpha) = 2 ecc_cos d alpha, alpha's wz column
    // from the angle form of the same section.
    for (int r : {servo::kSqrtA, servo::kPhi1, servo::kPhi2})
      for (int c : vector && r == servo::kPhi1 ? std::vector<int>{0, 1} : std::vector<int>{0, 1, 5})
        EXPECT_NEAR(m.L(r, c), 0, 1e-9 * m.L.row(r).norm());
    if (vector) {
      for (int c : {0, 1}) EXPECT_NEAR(m.L(servo::kAlpha, c), 0, 1e-9 * m.L.row(servo::kAlpha).norm());
      const double alpha_wz = servo::measure_section(s.contours).L(servo::kAlpha, 5);
      EXPECT_NEAR(m.L(servo::kAlpha, 5), -2 * m.features.s[servo::kPhi1] * alpha_wz, 1e-9);
      EXPECT_NEAR(m.L(servo::kPhi1, 5), 2 * m.features.s[servo::kAlpha] * alpha_wz, 1e-9);
    }
    // The redundant invariants' rows (servo.redundant_features) by the same differences.
    if (invariants.invariants == servo::ShapeInvariants::bounded && !vector) {
      const servo::SectionMeasurement mr = servo::measure_section(s.contours, invariants, true);
      ASSERT_TRUE(mr.redundant.defined);
      EXPECT_EQ(mr.L, m.L);
      servo::RedundantInteraction fd_r;
      for (int k = 0; k < 6; ++k) {
        const Vector6d e = Vector6d::Unit(k);
        const auto plus = servo::compute_redundant_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, h)).contours));
        const auto minus = servo::compute_redundant_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, -h)).contours));
        fd_r.col(k) = (plus.s - minus.s) / (2 * h);
      }
      for (int r = 0; r < servo::kRedundantCount; ++r) {
        const double rel = (mr.L_redundant.row(r) - fd_r.row(r)).norm() / mr.L_redundant.row(r).norm();
        EXPECT_LT(rel, 1e-4) << servo::kRedundantNames[r] << " at trial " << trial << "\nL  " << mr.L_redundant.row(r)
                             << "\nFD " << fd_r.row(r);
        for (int c : {0, 1, 5}) EXPECT_NEAR(mr.L_redundant(r, c), 0, 1e-9 * mr.L_redundant.row(r).norm());
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

INSTANTIATE_TEST_SUITE_P(ShapeInvariants, InteractionMatrix,
                         ::testing::Values(servo::FeatureSet{servo::ShapeInvariants::paper},
                                           servo::FeatureSet{servo::ShapeInvariants::bounded},
                                           servo::FeatureSet{servo::ShapeInvariants::bounded,
                                                             servo::Orientation::eccentricity_vector}),
                         [](const ::testing::TestParamInfo<servo::FeatureSet>& info) {
                           const bool vector = info.param.orientation == servo::Orientation::eccentricity_vector;
                           return std::string(servo::shape_invariants_name(info.param.invariants)) +
                                  (vector ? "_eccentricity_vector" : "");
                         });

TEST(Slicer, EllipsoidObservabilityMatchesABruteForceJacobian) {
  // Scenario A's five features on the ellipsoid (semi-axes 1, 2.5, 4 cm) at its target: L(s*) has
  // rank 5, and its row space is that of the features' Jacobian by central differences of the
  // sliced mesh, so the one free direction, and the observable part of any pose error, agree.
  const SlicingMesh mesh(make_ellipsoid(0.01, 0.025, 0.04, 5), "ellipsoid");
  const MeshSlicer slicer(mesh);
  const Eigen::Isometry3d X = pose(-0.007519, -0.006402, 0.058514, -0.859230, 1.279475, -1.399545);
  servo::FeatureMask mask(servo::kAllFeatures);
  mask.reset(servo::kPhi2);
  const double rho = 0.02, h = 1e-7;
  const servo::Observability o = servo::observability(servo::measure_section(slicer.slice(X).contours).L, mask, rho);
  EXPECT_EQ(o.rank, 5);
  Eigen::Matrix<double, 5, 6> J;
  const int rows[5] = {servo::kXg, servo::kYg, servo::kAlpha, servo::kSqrtA, servo::kPhi1};
  for (int k = 0; k < 6; ++k) {
    const Vector6d e = Vector6d::Unit(k);
    const auto plus = servo::compute_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, h)).contours));
    const auto minus = servo::compute_features(servo::compute_moments(slicer.slice(X * servo::twist_exp(e, -h)).contours));
    const servo::FeatureVector d = servo::feature_error(plus.s, minus.s) / (2 * h);
    for (int r = 0; r < 5; ++r) J(r, k) = d[rows[r]];
  }
  J.rightCols<3>() /= rho;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 5, 6>> svd(J, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 6, 5> V = svd.matrixV().leftCols<5>();
  EXPECT_LT((V * V.transpose() - o.projector).norm(), 1e-4);
  // The free direction: the features do not move along it (to first order), and it has no
  // observable part.
  Vector6d free = svd.matrixV().col(5);
  free.tail<3>() /= rho;
  EXPECT_LT(servo::observable_part(o, free).twist.norm(), 1e-4 * free.norm());
  EXPECT_LT((J * svd.matrixV().col(5)).norm(), 1e-6 * J.norm());
}

}  // namespace
}  // namespace usvs::sim
