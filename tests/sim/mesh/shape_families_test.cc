#include "sim/mesh/shape_families.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <vector>

#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

// The cut of the plane {p : normal . p = offset}, counted without the slicer (sim/imaging sits
// above this layer): its components (the straddling faces joined across straddling edges) and
// its perimeter (the length of each face's crossing segment).
struct PlaneCut {
  int components = 0;
  double perimeter = 0;
};
PlaneCut cut(const SlicingMesh& mesh, const Eigen::Vector3d& normal, double offset) {
  const auto height = [&](int v) { return normal.dot(mesh.vertices()[v]) - offset; };
  const auto straddles = [&](int a, int b) { return (height(a) >= 0) != (height(b) >= 0); };
  std::vector<int> parent(mesh.face_count(), -1);  // -1: not straddling
  const std::function<int(int)> root = [&](int f) { return parent[f] == f ? f : parent[f] = root(parent[f]); };
  PlaneCut out;
  for (int f = 0; f < mesh.face_count(); ++f) {
    const auto& face = mesh.faces()[f];
    std::vector<Eigen::Vector3d> ends;
    for (int k = 0; k < 3; ++k) {
      const int a = face[k], b = face[(k + 1) % 3];
      if (!straddles(a, b)) continue;
      const double t = height(a) / (height(a) - height(b));
      ends.push_back(mesh.vertices()[a] + t * (mesh.vertices()[b] - mesh.vertices()[a]));
    }
    if (ends.size() == 2) parent[f] = f, out.perimeter += (ends[0] - ends[1]).norm();
  }
  for (int f = 0; f < mesh.face_count(); ++f) {
    if (parent[f] < 0) continue;
    for (int k = 0; k < 3; ++k) {
      const int n = mesh.neighbor(f, k);
      if (parent[n] >= 0 && straddles(mesh.faces()[f][k], mesh.faces()[f][(k + 1) % 3])) parent[root(f)] = root(n);
    }
  }
  for (int f = 0; f < mesh.face_count(); ++f) out.components += parent[f] == f;
  return out;
}

class ShapeFamilies : public ::testing::TestWithParam<ShapeFamily> {};

TEST_P(ShapeFamilies, AreClosedCentredSizedAndDeterministic) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const TriangleMesh mesh = make_family_shape(GetParam(), seed, {.size_mm = 80, .target_faces = 20000});
    const ManifoldReport report = check_manifold(mesh);
    ASSERT_TRUE(report.closed_manifold()) << shape_family_name(GetParam()) << " " << seed << ": " << report.describe();
    const SlicingMesh closed(mesh, "shape");
    EXPECT_GT(closed.volume(), 0);
    EXPECT_NEAR((closed.upper() - closed.lower()).maxCoeff(), 0.08, 1e-9);
    EXPECT_LT(volume_centroid(mesh).norm(), 1e-9);
    EXPECT_GT(mesh.faces.size(), 17000u);
    EXPECT_LT(mesh.faces.size(), GetParam() == ShapeFamily::limbed ? 50000u : 24000u);  // the legs need a finer grid
    const TriangleMesh again = make_family_shape(GetParam(), seed, {.size_mm = 80, .target_faces = 20000});
    EXPECT_EQ(again.vertices, mesh.vertices);
  }
  EXPECT_NE(make_family_shape(GetParam(), 1).vertices, make_family_shape(GetParam(), 2).vertices);
}

INSTANTIATE_TEST_SUITE_P(Families, ShapeFamilies,
                         ::testing::Values(ShapeFamily::bone, ShapeFamily::vessel, ShapeFamily::lobed, ShapeFamily::limbed),
                         [](const auto& info) { return shape_family_name(info.param); });

TEST(ShapeFamilies, ALongBonesShaftIsThinnerThanItsEnds) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const SlicingMesh mesh(make_family_shape(ShapeFamily::bone, seed), "bone");
    const double length = mesh.upper().x() - mesh.lower().x();
    const double middle = 0.5 * (mesh.upper().x() + mesh.lower().x());
    const PlaneCut shaft = cut(mesh, Eigen::Vector3d::UnitX(), middle);
    EXPECT_EQ(shaft.components, 1) << seed;
    EXPECT_LT(shaft.perimeter, 0.75 * cut(mesh, Eigen::Vector3d::UnitX(), mesh.upper().x() - 0.08 * length).perimeter) << seed;
  }
}

TEST(ShapeFamilies, AnAnimalsLegsCrossAPlaneBelowItsTrunkAsFourSections) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const SlicingMesh mesh(make_family_shape(ShapeFamily::limbed, seed), "limbed");
    const double height = mesh.upper().z() - mesh.lower().z();
    EXPECT_EQ(cut(mesh, Eigen::Vector3d::UnitZ(), mesh.lower().z() + 0.2 * height).components, 4) << seed;
  }
}

TEST(ShapeFamilies, AVesselsBranchesSplitSomeCrossSection) {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const SlicingMesh mesh(make_family_shape(ShapeFamily::vessel, seed), "vessel");
    int most = 0;
    for (double t = 0.05; t < 1; t += 0.05)
      most = std::max(most, cut(mesh, Eigen::Vector3d::UnitX(), mesh.lower().x() + t * (mesh.upper().x() - mesh.lower().x())).components);
    EXPECT_GE(most, 2) << seed;
  }
}

TEST(ShapeFamilies, NamesRoundTripAndBadParametersAreRefused) {
  for (const std::string& name : shape_family_names()) EXPECT_EQ(shape_family_name(shape_family_from_name(name)), name);
  EXPECT_THROW(shape_family_from_name("kidney"), std::invalid_argument);
  EXPECT_THROW(make_family_shape(ShapeFamily::bone, 0, {.irregularity = 3}), std::invalid_argument);
  EXPECT_THROW(make_family_shape(ShapeFamily::vessel, 0, {.target_faces = 100}), std::invalid_argument);
}

}  // namespace
}  // namespace usvs::sim
