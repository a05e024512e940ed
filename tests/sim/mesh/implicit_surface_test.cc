#include "sim/mesh/implicit_surface.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace usvs::sim {
namespace {

TEST(ImplicitSurface, SphereIsAClosedOutwardManifoldOnTheSurface) {
  const double r = 0.02, cell = r / 20;
  const TriangleMesh mesh = mesh_level_set([&](const Eigen::Vector3d& p) { return p.norm() - r; },
                                           Eigen::Vector3d::Constant(-1.2 * r), Eigen::Vector3d::Constant(1.2 * r), cell);
  const ManifoldReport report = check_manifold(mesh);
  EXPECT_TRUE(report.closed_manifold()) << report.describe();
  const SlicingMesh closed(mesh, "sphere");
  // Outward faces give a positive enclosed volume, within the faceting's error of the ball's.
  const double exact = 4.0 / 3 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(closed.volume(), exact, 0.01 * exact);
  // Each vertex is on its grid edge's interpolated zero, clamped to the middle 80 %: within a
  // tenth of a cell plus the interpolation's curvature error (cell^2 / r) of the sphere.
  for (const Eigen::Vector3d& v : mesh.vertices) ASSERT_LT(std::abs(v.norm() - r), 0.1 * cell + cell * cell / r);
}

TEST(ImplicitSurface, SeparateBlobsAreSeparateComponentsAndAThinNeckStaysJoined) {
  const double r = 0.01;
  const auto two = [&](double gap) {
    return [=](const Eigen::Vector3d& p) {
      return std::min((p - Eigen::Vector3d(-r - gap / 2, 0, 0)).norm() - r, (p - Eigen::Vector3d(r + gap / 2, 0, 0)).norm() - r);
    };
  };
  const Eigen::Vector3d lower(-2.5 * r, -1.2 * r, -1.2 * r), upper(2.5 * r, 1.2 * r, 1.2 * r);
  // Euler characteristic V - E + F = 2 per sphere-like component (E = 3F / 2 on a closed mesh).
  const auto components = [](const TriangleMesh& m) {
    return static_cast<int>(m.vertices.size() - m.faces.size() / 2) / 2;
  };
  EXPECT_EQ(components(mesh_level_set(two(0.004), lower, upper, r / 10)), 2);
  EXPECT_EQ(components(mesh_level_set(two(-0.004), lower, upper, r / 10)), 1);
}

TEST(ImplicitSurface, ANowherePositiveFunctionIsRefused) {
  EXPECT_THROW(mesh_level_set([](const Eigen::Vector3d&) { return 1.0; }, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 0.1),
               std::invalid_argument);
}

}  // namespace
}  // namespace usvs::sim
