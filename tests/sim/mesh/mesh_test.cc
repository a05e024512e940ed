#include "sim/mesh/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

// Unit cube [0,1]^3 as 8 shared vertices and 12 outward (counter-clockwise) triangles.
TriangleMesh indexed_cube() {
  TriangleMesh cube;
  cube.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  cube.faces = {{0, 2, 1}, {0, 3, 2},   // z = 0, normal -z
                {4, 5, 6}, {4, 6, 7},   // z = 1
                {0, 1, 5}, {0, 5, 4},   // y = 0
                {3, 7, 6}, {3, 6, 2},   // y = 1
                {0, 4, 7}, {0, 7, 3},   // x = 0
                {1, 2, 6}, {1, 6, 5}};  // x = 1
  return cube;
}

// The same cube as STL stores it: every face with its own three vertices.
TriangleMesh cube_soup() {
  const TriangleMesh cube = indexed_cube();
  TriangleMesh soup;
  for (const auto& face : cube.faces) {
    const int first = static_cast<int>(soup.vertices.size());
    for (int index : face) soup.vertices.push_back(cube.vertices[index]);
    soup.faces.push_back({first, first + 1, first + 2});
  }
  return soup;
}

TEST(MeshWeld, CubeSoupWeldsToEightVerticesAndTwelveFaces) {
  const TriangleMesh soup = cube_soup();
  ASSERT_EQ(soup.vertices.size(), 36u);
  EXPECT_EQ(check_manifold(soup).open_edges, 36);

  const TriangleMesh welded = weld_vertices(soup, 1e-9);
  EXPECT_EQ(welded.vertices.size(), 8u);
  EXPECT_EQ(welded.faces.size(), 12u);
  EXPECT_TRUE(check_manifold(welded).closed_manifold()) << check_manifold(welded).describe();
  EXPECT_DOUBLE_EQ(signed_volume(welded), 1.0);
}

TEST(MeshWeld, MergesAcrossGridCellBoundariesButNotBeyondTolerance) {
  const double tolerance = 1e-6;
  // 41 pairs 2e-8 apart along each axis, the pairs 3 tolerances apart and shifted by k/40 of a
  // tolerance: wherever the welder's grid lines fall, some pairs straddle one, and every pair
  // must merge with nothing else.
  for (int axis = 0; axis < 3; ++axis) {
    TriangleMesh mesh;
    for (int k = 0; k <= 40; ++k) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p[axis] = 3 * tolerance * k + tolerance * k / 40.0 - 1e-8;
      mesh.vertices.push_back(p);
      p[axis] += 2e-8;
      mesh.vertices.push_back(p);
    }
    mesh.vertices.push_back(mesh.vertices.back() + Eigen::Vector3d::Unit(axis) * 2e-6);  // 2e-6 from the last
    const TriangleMesh welded = weld_vertices(mesh, tolerance);
    ASSERT_EQ(welded.vertices.size(), 42u) << "axis " << axis;
    for (int k = 0; k <= 40; ++k) EXPECT_EQ(welded.vertices[k], mesh.vertices[2 * k]);  // the first of a pair represents it
    EXPECT_EQ(welded.vertices[41], mesh.vertices.back());
  }
}

TEST(MeshWeld, ZeroToleranceMergesOnlyExactDuplicates) {
  TriangleMesh mesh;
  mesh.vertices = {{0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, {0.5, 0.5, std::nextafter(0.5, 1.0)}};
  EXPECT_EQ(weld_vertices(mesh, 0.0).vertices.size(), 2u);
}

TEST(MeshWeld, IsDeterministic) {
  const TriangleMesh soup = weld_vertices(cube_soup(), 1e-9);
  const TriangleMesh again = weld_vertices(cube_soup(), 1e-9);
  EXPECT_EQ(soup.vertices, again.vertices);
  EXPECT_EQ(soup.faces, again.faces);
}

TEST(MeshWeld, DropsFacesCollapsedByTheWeldAndKeepsNonFiniteVerticesApart) {
  TriangleMesh mesh = indexed_cube();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  mesh.vertices.push_back({1e-12, 0, 0});  // index 8: welds onto vertex 0
  mesh.vertices.push_back({nan, 0, 0});
  mesh.vertices.push_back({nan, 0, 0});
  mesh.faces.push_back({0, 8, 1});  // a sliver that collapses to an edge
  const TriangleMesh welded = weld_vertices(mesh, 1e-9);
  EXPECT_EQ(welded.faces.size(), 12u);
  EXPECT_EQ(welded.vertices.size(), 10u);  // 8 corners + the two NaN vertices, unmerged
  EXPECT_EQ(check_manifold(welded).non_finite_vertices, 2);
}

TEST(MeshManifold, ClosedCubeReportsNothing) {
  const ManifoldReport report = check_manifold(indexed_cube());
  EXPECT_TRUE(report.closed_manifold());
  EXPECT_EQ(report.describe(), "closed 2-manifold");
}

TEST(MeshManifold, CubeWithOneFaceRemovedHasExactlyThreeOpenEdges) {
  TriangleMesh cube = indexed_cube();
  cube.faces.pop_back();
  const ManifoldReport report = check_manifold(cube);
  EXPECT_EQ(report.open_edges, 3);
  EXPECT_EQ(report.non_manifold_edges, 0);
  EXPECT_EQ(report.misoriented_edges, 0);
  EXPECT_FALSE(report.closed_manifold());
  EXPECT_EQ(report.describe(), "3 open edges");
}

TEST(MeshManifold, TwoTetrahedraSharingAnEdgeAreNonManifold) {
  TriangleMesh mesh;
  // Tetrahedra {0,1,2,3} and {0,1,4,5} share only the edge 0-1, which four faces then use.
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3},
                {0, 4, 1}, {0, 1, 5}, {0, 5, 4}, {1, 4, 5}};
  const ManifoldReport report = check_manifold(mesh);
  EXPECT_EQ(report.non_manifold_edges, 1);
  EXPECT_EQ(report.open_edges, 0);
  EXPECT_EQ(report.describe(), "1 non-manifold edge");
}

TEST(MeshManifold, FlippedFaceMisorientsItsThreeEdges) {
  TriangleMesh cube = indexed_cube();
  std::swap(cube.faces[4][1], cube.faces[4][2]);
  const ManifoldReport report = check_manifold(cube);
  EXPECT_EQ(report.misoriented_edges, 3);
  EXPECT_EQ(report.open_edges, 0);
  EXPECT_EQ(report.non_manifold_edges, 0);
}

TEST(MeshManifold, CountsDegenerateFaces) {
  TriangleMesh cube = indexed_cube();
  cube.vertices.push_back({0.5, 0, 0});  // 8: on the edge 0-1
  cube.faces.push_back({0, 0, 1});       // repeated index
  cube.faces.push_back({0, 8, 1});       // collinear: zero area
  cube.faces.push_back({0, 1, 99});      // index out of range
  EXPECT_EQ(check_manifold(cube).degenerate_faces, 3);
}

TEST(MeshManifold, TinyButWellShapedFacesAreNotDegenerate) {
  TriangleMesh cube = indexed_cube();
  for (auto& v : cube.vertices) v *= 1e-7;  // faces of 1e-14 m^2
  EXPECT_TRUE(check_manifold(cube).closed_manifold());
}

TEST(MeshManifold, CountsDuplicateFacesWhateverTheirOrientation) {
  TriangleMesh cube = indexed_cube();
  cube.faces.push_back({cube.faces[0][0], cube.faces[0][2], cube.faces[0][1]});
  const ManifoldReport report = check_manifold(cube);
  EXPECT_EQ(report.duplicate_faces, 2);
  EXPECT_EQ(report.non_manifold_edges, 3);
}

TEST(MeshManifold, CountsNonFiniteVertices) {
  TriangleMesh cube = indexed_cube();
  cube.vertices[6].y() = std::numeric_limits<double>::infinity();
  cube.vertices[7].x() = std::numeric_limits<double>::quiet_NaN();
  const ManifoldReport report = check_manifold(cube);
  EXPECT_EQ(report.non_finite_vertices, 2);
  EXPECT_EQ(report.degenerate_faces, 0);
  EXPECT_EQ(report.describe(), "2 non-finite vertices");
}

TEST(MeshManifold, DescribeListsEveryDefectInOrder) {
  ManifoldReport report;
  report.open_edges = 1;
  report.degenerate_faces = 2;
  report.non_finite_vertices = 1;
  EXPECT_EQ(report.describe(), "1 open edge, 2 degenerate faces, 1 non-finite vertex");
}

TEST(MeshVolume, SignIsPositiveOutwardAndOriginDoesNotMatter) {
  TriangleMesh cube = indexed_cube();
  EXPECT_DOUBLE_EQ(signed_volume(cube), 1.0);
  for (auto& v : cube.vertices) v += Eigen::Vector3d(3, -2, 5);
  EXPECT_NEAR(signed_volume(cube), 1.0, 1e-12);
  for (auto& face : cube.faces) std::swap(face[1], face[2]);
  EXPECT_NEAR(signed_volume(cube), -1.0, 1e-12);
}

TEST(SlicingMesh, RejectsAnOpenMeshNamingTheSource) {
  TriangleMesh cube = indexed_cube();
  cube.faces.pop_back();
  try {
    SlicingMesh mesh(cube, "organ.stl");
    FAIL() << "an open mesh was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "organ.stl: mesh = 3 open edges: expected a closed, consistently oriented 2-manifold "
              "(`usvs mesh repair` closes small holes and orients the faces)");
  }
}

TEST(SlicingMesh, RejectsAnEmptyMesh) {
  EXPECT_THROW(SlicingMesh(TriangleMesh{}, "empty"), InputError);
}

TEST(SlicingMesh, FlipsAnInwardMeshSoThatNormalsPointOut) {
  TriangleMesh cube = indexed_cube();
  for (auto& face : cube.faces) std::swap(face[1], face[2]);
  const SlicingMesh mesh(cube, "inward");
  EXPECT_NEAR(mesh.volume(), 1.0, 1e-12);
  const Eigen::Vector3d centre(0.5, 0.5, 0.5);
  for (int f = 0; f < mesh.face_count(); ++f) {
    const auto& face = mesh.faces()[f];
    const Eigen::Vector3d face_centre =
        (mesh.vertices()[face[0]] + mesh.vertices()[face[1]] + mesh.vertices()[face[2]]) / 3.0;
    EXPECT_NEAR(mesh.face_normal(f).norm(), 1.0, 1e-12);
    EXPECT_NEAR(mesh.face_normal(f).dot(face_centre - centre), 0.5, 1e-12) << "face " << f;
  }
}

TEST(SlicingMesh, BoundsAndVolume) {
  TriangleMesh cube = indexed_cube();
  for (auto& v : cube.vertices) v = v.cwiseProduct(Eigen::Vector3d(0.02, 0.03, 0.04)).eval();
  const SlicingMesh mesh(cube, "box");
  EXPECT_EQ(mesh.lower(), Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(mesh.upper(), Eigen::Vector3d(0.02, 0.03, 0.04));
  EXPECT_NEAR(mesh.volume(), 0.02 * 0.03 * 0.04, 1e-18);
}

// For every edge k of every face f: the face across it runs the same two vertices the other way
// and sees f across that edge.
void expect_symmetric_neighbours(const SlicingMesh& mesh) {
  for (int f = 0; f < mesh.face_count(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int g = mesh.neighbor(f, k);
      ASSERT_GE(g, 0);
      ASSERT_LT(g, mesh.face_count());
      ASSERT_NE(g, f);
      const int from = mesh.faces()[f][k], to = mesh.faces()[f][(k + 1) % 3];
      int back = -1;
      for (int j = 0; j < 3; ++j) {
        if (mesh.faces()[g][j] == to && mesh.faces()[g][(j + 1) % 3] == from) back = j;
      }
      ASSERT_GE(back, 0) << "face " << g << " does not run edge " << to << "->" << from;
      ASSERT_EQ(mesh.neighbor(g, back), f);
    }
  }
}

TEST(SlicingMesh, NeighboursOfCubeAreSymmetric) {
  expect_symmetric_neighbours(SlicingMesh(indexed_cube(), "cube"));
}

TEST(SlicingMesh, NeighboursOfIcosphereAreSymmetric) {
  expect_symmetric_neighbours(SlicingMesh(make_sphere(0.02, 3), "sphere"));
}

TEST(SlicingMesh, HalfMillionFaceMeshBuildsWithSymmetricNeighbours) {
  const SlicingMesh mesh(make_ellipsoid_with_faces(0.01, 0.025, 0.04, 500000), "uv-ellipsoid");
  EXPECT_GT(mesh.face_count(), 450000);
  expect_symmetric_neighbours(mesh);
}

}  // namespace
}  // namespace usvs::sim
