#include "sim/mesh/face_tree.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "sim/mesh/mesh_shapes.h"
#include "sim/mesh/organ_shape.h"

namespace usvs::sim {
namespace {

// The answer by definition: every face with a vertex on each side of the plane (or on it).
std::vector<int> brute_force(const SlicingMesh& mesh, const Eigen::Vector3d& origin, const Eigen::Vector3d& normal) {
  std::vector<int> hits;
  for (int f = 0; f < mesh.face_count(); ++f) {
    double lo = 1e300, hi = -1e300;
    for (int v : mesh.faces()[f]) {
      const double h = normal.dot(mesh.vertices()[v] - origin);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    if (lo <= 0 && hi >= 0) hits.push_back(f);
  }
  return hits;
}

TEST(FaceTree, FindsExactlyTheFacesEveryRandomPlaneMeets) {
  const SlicingMesh mesh(make_organ_shape(7, {.target_faces = 20000}), "organ 7");
  const FaceTree tree(mesh);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss;
  const Eigen::Vector3d centre = 0.5 * (mesh.lower() + mesh.upper());
  const double size = (mesh.upper() - mesh.lower()).norm();
  int non_empty = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d normal = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const Eigen::Vector3d origin = centre + 0.3 * size * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    const std::vector<int> expected = brute_force(mesh, origin, normal);
    ASSERT_EQ(tree.faces_meeting_plane(origin, normal), expected) << "trial " << trial;
    non_empty += !expected.empty();
  }
  EXPECT_GT(non_empty, 50);  // the planes did cut the organ, not only miss it
}

// The window query visits every face that meets the plane with a vertex inside the window's
// slabs (a subset of the faces whose box reaches the window), and only faces meeting the plane's
// slab boxes; stopping at a hit returns true.
TEST(FaceTree, WindowQueryVisitsEveryFaceMeetingTheWindow) {
  const SlicingMesh mesh(make_organ_shape(7, {.target_faces = 20000}), "organ 7");
  const FaceTree tree(mesh);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;
  const Eigen::Vector3d centre = 0.5 * (mesh.lower() + mesh.upper());
  const double size = (mesh.upper() - mesh.lower()).norm();
  int pruned = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized().toRotationMatrix();
    const FaceTree::PlaneWindow window{centre + 0.1 * size * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)),
                                       R.col(2), R.col(0), R.col(1), -0.2 * size, 0.1 * size, 0, 0.15 * size};
    std::vector<int> visited;
    EXPECT_FALSE(tree.find_face_near_window(window, [&](int f) { return visited.push_back(f), false; }));
    std::sort(visited.begin(), visited.end());
    const std::vector<int> meeting = brute_force(mesh, window.origin, window.normal);
    int inside = 0;
    for (int f : meeting) {
      bool vertex_inside = false;
      for (int v : mesh.faces()[f]) {
        const Eigen::Vector3d d = mesh.vertices()[v] - window.origin;
        const double a = window.u.dot(d), b = window.v.dot(d);
        vertex_inside |= a >= window.u_min && a <= window.u_max && b >= window.v_min && b <= window.v_max;
      }
      if (!vertex_inside) continue;
      ++inside;
      ASSERT_TRUE(std::binary_search(visited.begin(), visited.end(), f)) << "trial " << trial << " face " << f;
    }
    pruned += static_cast<int>(visited.size()) < static_cast<int>(meeting.size());
    if (inside > 0) {
      const int first = *std::min_element(visited.begin(), visited.end());
      EXPECT_TRUE(tree.find_face_near_window(window, [&](int f) { return f == first; }));
    }
  }
  EXPECT_GT(pruned, 20);  // the window does prune faces the whole plane meets
}

TEST(FaceTree, CountsAFaceThePlaneOnlyTouchesAtAVertex) {
  const SlicingMesh cube(make_ellipsoid(1, 1, 1, 1), "icosphere");
  const FaceTree tree(cube);
  // The plane through one vertex, tangent-ish: every face around that vertex touches it.
  const Eigen::Vector3d v = cube.vertices()[0];
  const std::vector<int> hits = tree.faces_meeting_plane(v, v.normalized());
  EXPECT_EQ(hits, brute_force(cube, v, v.normalized()));
  EXPECT_GE(hits.size(), 5u);  // an icosphere vertex has valence 5 or 6
}

TEST(FaceTree, IsCompactAndBalanced) {
  const SlicingMesh mesh(make_ellipsoid_with_faces(0.01, 0.02, 0.03, 100000), "ellipsoid");
  const FaceTree tree(mesh);
  // Full leaves: about 2 F / kLeafFaces nodes of 32 bytes, plus 4 bytes a face of order.
  EXPECT_LE(tree.node_count(), 2 * static_cast<std::size_t>(mesh.face_count()) / FaceTree::kLeafFaces + 2);
  EXPECT_LE(tree.memory_bytes(), 21 * static_cast<std::size_t>(mesh.face_count()));
}

}  // namespace
}  // namespace usvs::sim
