#include "sim/mesh/mesh_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "sim/core/input_error.h"
#include "tests/test_support.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

namespace fs = std::filesystem;

// Each test writes into its own fresh directory, removed afterwards.
class MeshIo : public test::TempDirTest {
 protected:
  MeshIo() : test::TempDirTest("usvs_mesh_io_") {}

  // Loads and returns the error message, failing the test when nothing is thrown.
  static std::string load_error(const std::string& file, const MeshLoadOptions& options = {}) {
    try {
      load_mesh(file, options);
    } catch (const InputError& error) {
      return error.what();
    }
    ADD_FAILURE() << "no InputError for " << file;
    return "";
  }

};

// A tetrahedron of unit legs, volume 1/6, as an ASCII STL with the given third-vertex text.
std::string ascii_stl_tetrahedron(const std::string& apex_x = "0") {
  auto facet = [](const std::string& a, const std::string& b, const std::string& c) {
    return "  facet normal 0 0 0\n    outer loop\n      vertex " + a + "\n      vertex " + b +
           "\n      vertex " + c + "\n    endloop\n  endfacet\n";
  };
  const std::string o = "0 0 0", x = "1 0 0", y = "0 1 0", z = apex_x + " 0 1";
  return "solid tetra\n" + facet(o, y, x) + facet(o, x, z) + facet(o, z, y) + facet(x, y, z) +
         "endsolid tetra\n";
}

// Unit cube as OFF with quadrilateral faces (assimp triangulates them).
const char* const kOffCube =
    "OFF\n"
    "# unit cube\n"
    "8 6 12\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 3 7 6 2\n4 0 4 7 3\n4 1 2 6 5\n";

TEST_F(MeshIo, RoundTripKeepsTopologyAndVolumeForEveryWritableFormat) {
  const TriangleMesh ellipsoid = make_ellipsoid(0.01, 0.025, 0.04, 4);
  const double volume = signed_volume(ellipsoid);
  for (const std::string extension : {".stl", ".obj", ".ply"}) {
    const std::string file = path("ellipsoid" + extension);
    save_mesh(ellipsoid, file);
    const TriangleMesh loaded = load_mesh(file);
    EXPECT_EQ(loaded.vertices.size(), ellipsoid.vertices.size()) << extension;
    EXPECT_EQ(loaded.faces.size(), ellipsoid.faces.size()) << extension;
    EXPECT_TRUE(check_manifold(loaded).closed_manifold()) << extension;
    // Files store single-precision coordinates.
    EXPECT_NEAR(signed_volume(loaded), volume, 1e-5 * volume) << extension;
  }
}

TEST_F(MeshIo, StlIsWrittenAsBinaryAndObjWithoutMaterialFile) {
  const TriangleMesh sphere = make_sphere(0.02, 2);
  save_mesh(sphere, path("sphere.stl"));
  EXPECT_EQ(fs::file_size(path("sphere.stl")), 84 + 50 * sphere.faces.size());
  save_mesh(sphere, path("sphere.obj"));
  EXPECT_FALSE(fs::exists(path("sphere.mtl")));
}

TEST_F(MeshIo, HandWrittenAsciiStlLoadsWeldedAndScaled) {
  const std::string file = write("tetra.stl", ascii_stl_tetrahedron());
  MeshLoadOptions millimetres;
  millimetres.scale = 0.001;
  const TriangleMesh mesh = load_mesh(file, millimetres);
  EXPECT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.faces.size(), 4u);
  EXPECT_TRUE(check_manifold(mesh).closed_manifold()) << check_manifold(mesh).describe();
  EXPECT_NEAR(signed_volume(mesh), 1e-9 / 6, 1e-24);
}

TEST_F(MeshIo, HandWrittenOffWithQuadsLoadsTriangulated) {
  const SlicingMesh cube = load_slicing_mesh(write("cube.off", kOffCube));
  EXPECT_EQ(cube.vertices().size(), 8u);
  EXPECT_EQ(cube.face_count(), 12);
  EXPECT_NEAR(cube.volume(), 1.0, 1e-12);
  EXPECT_EQ(cube.upper(), Eigen::Vector3d(1, 1, 1));
}

TEST_F(MeshIo, ObjObjectsAreConcatenatedAndWeldedIntoOneSurface) {
  // The tetrahedron split over two objects: only together do they close.
  const std::string file = write("split.obj",
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                 "o first\nf 1 3 2\nf 1 2 4\n"
                                 "o second\nf 1 4 3\nf 2 3 4\n");
  const SlicingMesh mesh = load_slicing_mesh(file);
  EXPECT_EQ(mesh.face_count(), 4);
  EXPECT_EQ(mesh.vertices().size(), 4u);
  EXPECT_NEAR(mesh.volume(), 1.0 / 6, 1e-7);
}

TEST_F(MeshIo, HeaderCountsThatCannotFitInTheFileAreRefusedBeforeParsing) {
  // assimp allocates what an OFF or PLY header declares; a count beyond the file's bytes is an
  // InputError naming the file, the header, the count and the file size.
  const std::string off = write("huge.off", "OFF\n4 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
  const std::string off_message = test::input_error_of([&] { load_mesh(off); });
  EXPECT_NE(off_message.find(off), std::string::npos) << off_message;
  EXPECT_NE(off_message.find("header = 4000000000 faces"), std::string::npos) << off_message;
  EXPECT_NE(off_message.find("bytes"), std::string::npos) << off_message;

  const std::string ply = write("huge.ply",
                                "ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nproperty float x\n"
                                "property float y\nproperty float z\nelement face 1\n"
                                "property list uchar int vertex_indices\nend_header\n0 0 0\n3 0 0 0\n");
  const std::string ply_message = test::input_error_of([&] { load_mesh(ply); });
  EXPECT_NE(ply_message.find("vertex elements"), std::string::npos) << ply_message;

  // The same headers with honest counts still load (the cube in OFF, by its own test).
  EXPECT_EQ(load_mesh(write("cube.off", kOffCube)).faces.size(), 12u);
}

TEST_F(MeshIo, UppercaseExtensionIsAccepted) {
  EXPECT_EQ(load_mesh(write("TETRA.STL", ascii_stl_tetrahedron())).faces.size(), 4u);
}

TEST_F(MeshIo, MissingFileIsAnInputErrorNamingIt) {
  const std::string file = path("absent.stl");
  EXPECT_EQ(load_error(file), file + ": file = " + file + ": expected an existing readable mesh file");
}

TEST_F(MeshIo, DirectoryIsNotAMeshFile) {
  fs::create_directory(path("folder.stl"));
  EXPECT_NE(load_error(path("folder.stl")).find("expected an existing readable mesh file"),
            std::string::npos);
}

TEST_F(MeshIo, UnknownExtensionIsAnInputError) {
  const std::string file = write("mesh.xyz", "0 0 0\n");
  EXPECT_EQ(load_error(file), file + ": extension = .xyz: expected one of .stl, .obj, .ply, .off");
}

TEST_F(MeshIo, EmptyFileIsAnInputError) {
  for (const std::string name : {"empty.stl", "empty.obj", "empty.ply", "empty.off"}) {
    const std::string file = write(name, "");
    EXPECT_EQ(load_error(file), file + ": faces = 0 (empty file): expected a mesh with at least one triangle");
  }
}

TEST_F(MeshIo, GarbagePlyHeaderIsRefusedBeforeAssimp) {
  const std::string file = write("garbage.ply", "this is not a mesh at all\n\x01\x02\x03");
  EXPECT_EQ(load_error(file), file + ": header = no 'end_header' line: expected a PLY header ending in an 'end_header' line");
}

TEST_F(MeshIo, StlWithoutFacetsIsAnInputError) {
  const std::string file = write("nothing.stl", "solid nothing\nendsolid nothing\n");
  EXPECT_EQ(load_error(file), file + ": faces = 0: expected a mesh with at least one triangle");
}

TEST_F(MeshIo, GarbageIsAnInputErrorWithAssimpsReason) {
  // (.ply garbage is refused before assimp: see GarbagePlyHeaderIsRefusedBeforeAssimp.)
  for (const std::string name : {"garbage.stl", "garbage.off"}) {
    const std::string file = write(name, "this is not a mesh at all\n\x01\x02\x03");
    const std::string message = load_error(file);
    EXPECT_EQ(message.rfind(file + ": file = unreadable (", 0), 0u) << message;
    EXPECT_NE(message.find("): expected a valid STL, OBJ, PLY or OFF mesh file"), std::string::npos)
        << message;
  }
}

// assimp renumbers vertices while joining them, so the index is assimp's; the coordinates in the
// message are what locate the vertex in the file.
void expect_non_finite_vertex_error(const std::string& message, const std::string& file,
                                    const std::string& coordinates) {
  EXPECT_EQ(message.rfind(file + ": vertex ", 0), 0u) << message;
  const std::string ending = " = " + coordinates + ": expected finite coordinates";
  ASSERT_GT(message.size(), ending.size()) << message;
  EXPECT_EQ(message.substr(message.size() - ending.size()), ending) << message;
}

TEST_F(MeshIo, NonFiniteCoordinatesAreAnInputErrorNamingTheVertex) {
  const std::string stl = write("nan.stl", ascii_stl_tetrahedron("nan"));
  expect_non_finite_vertex_error(load_error(stl), stl, "(nan, 0, 1)");

  const std::string obj = write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nv 0 0 1\n"
                                           "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  expect_non_finite_vertex_error(load_error(obj), obj, "(0, nan, 0)");

  const std::string off = write("inf.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 inf\n"
                                           "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_non_finite_vertex_error(load_error(off), off, "(0, 0, inf)");

  const std::string ply = write("nan.ply",
                                "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                                "property float y\nproperty float z\nelement face 4\n"
                                "property list uchar int vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n0 1 0\nnan 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_non_finite_vertex_error(load_error(ply), ply, "(nan, 0, 1)");
}

// Binary STL has its own reader (mesh_io.cc): it must give what the assimp path gives for the
// same triangles, written as ASCII STL.
TEST_F(MeshIo, BinaryStlReaderAgreesWithAssimpOnTheSameTriangles) {
  const TriangleMesh kidney = make_kidney(3);
  const std::string binary = path("kidney.stl");
  save_mesh(kidney, binary);
  // The same floats as text: %.9g round-trips a float exactly.
  std::string ascii = "solid k\n";
  char line[160];
  for (const auto& f : kidney.faces) {
    ascii += "facet normal 0 0 0\nouter loop\n";
    for (int k : f) {
      std::snprintf(line, sizeof(line), "vertex %.9g %.9g %.9g\n", static_cast<float>(kidney.vertices[k].x()),
                    static_cast<float>(kidney.vertices[k].y()), static_cast<float>(kidney.vertices[k].z()));
      ascii += line;
    }
    ascii += "endloop\nendfacet\n";
  }
  ascii += "endsolid k\n";
  const std::string text = write("kidney_ascii.stl", ascii);
  const MeshLoadOptions scaled{.scale = 1000.0, .weld_tolerance = 1e-6};
  const TriangleMesh from_binary = load_mesh(binary, scaled), from_ascii = load_mesh(text, scaled);
  EXPECT_EQ(from_binary.faces, from_ascii.faces);
  ASSERT_EQ(from_binary.vertices.size(), from_ascii.vertices.size());
  // assimp's ASCII parser may miss a float by an ulp (2e-6 mm at 20 mm); the binary reader is exact.
  for (std::size_t v = 0; v < from_binary.vertices.size(); ++v)
    EXPECT_LT((from_binary.vertices[v] - from_ascii.vertices[v]).norm(), 1e-5) << "vertex " << v;
  EXPECT_EQ(from_binary.faces.size(), kidney.faces.size());
  EXPECT_EQ(from_binary.vertices.size(), kidney.vertices.size());
  EXPECT_TRUE(check_manifold(from_binary).closed_manifold());
}

TEST_F(MeshIo, BinaryStlWithANonFiniteCornerNamesItsVertex) {
  TriangleMesh tetra;
  tetra.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tetra.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const std::string file = path("tetra.stl");
  save_mesh(tetra, file);
  // Corner 1 of face 2 (vertex 3 * 2 + 1 = 7, as assimp numbers STL corners) becomes NaN.
  std::fstream patch(file, std::ios::in | std::ios::out | std::ios::binary);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  patch.seekp(84 + 50 * 2 + 12 + 12 * 1);
  patch.write(reinterpret_cast<const char*>(&nan), sizeof(nan));
  patch.close();
  const std::string message = load_error(file);
  EXPECT_NE(message.find(file + ": vertex 7 = (nan, "), std::string::npos) << message;
  EXPECT_NE(message.find("expected finite coordinates"), std::string::npos) << message;
}

TEST_F(MeshIo, ScaleThatOverflowsACoordinateIsCaught) {
  const std::string file = write("far.off", "OFF\n4 4 0\n0 0 0\n1e30 0 0\n0 1 0\n0 0 1\n"
                                            "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  MeshLoadOptions huge;
  huge.scale = 1e300;
  expect_non_finite_vertex_error(load_error(file, huge), file, "(inf, 0, 0)");
}

TEST_F(MeshIo, BadScaleIsRejectedBeforeTheFileIsRead) {
  // The file does not exist: the scale must be what is reported.
  const std::string file = path("kidney.stl");
  for (const double scale : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity()}) {
    MeshLoadOptions options;
    options.scale = scale;
    const std::string message = load_error(file, options);
    EXPECT_EQ(message.rfind(file + ": mesh-scale = ", 0), 0u) << message;
    EXPECT_NE(message.find(": expected a finite number > 0"), std::string::npos) << message;
  }
  MeshLoadOptions negative;
  negative.scale = -1;
  EXPECT_EQ(load_error(file, negative), file + ": mesh-scale = -1: expected a finite number > 0");
  MeshLoadOptions zero;
  zero.scale = 0;
  EXPECT_EQ(load_error(file, zero), file + ": mesh-scale = 0: expected a finite number > 0");
}

TEST_F(MeshIo, LoadSlicingMeshRejectsAnOpenSurfaceNamingTheFile) {
  const std::string file = write("open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                             "f 1 3 2\nf 1 2 4\nf 1 4 3\n");
  try {
    load_slicing_mesh(file);
    FAIL() << "an open surface was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              file + ": mesh = 3 open edges: expected a closed, consistently oriented 2-manifold "
              "(`usvs mesh repair` closes small holes and orients the faces)");
  }
}

TEST_F(MeshIo, SaveRejectsFormatsItCannotWrite) {
  const TriangleMesh sphere = make_sphere(0.02, 1);
  for (const std::string name : {"sphere.off", "sphere.xyz", "sphere"}) {
    try {
      save_mesh(sphere, path(name));
      ADD_FAILURE() << "saved " << name;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(path(name) + ": extension = "), std::string::npos);
      EXPECT_NE(std::string(error.what()).find("expected one of .stl, .obj, .ply"), std::string::npos);
    }
    EXPECT_FALSE(fs::exists(path(name)));
  }
}

TEST_F(MeshIo, SaveIntoMissingDirectoryIsAnInputError) {
  const std::string file = path("no/such/dir/sphere.stl");
  try {
    save_mesh(make_sphere(0.02, 1), file);
    FAIL() << "wrote into a missing directory";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind(file + ": file = not written", 0), 0u) << error.what();
    EXPECT_NE(std::string(error.what()).find("expected a writable path"), std::string::npos);
  }
}

}  // namespace
}  // namespace usvs::sim
