// Regressions found by tests/fuzz/fuzz_mesh_loader: each file under tests/fuzz/regressions/ once
// crashed, aborted, hung or leaked inside load_mesh (assimp). Loading must end in usvs::InputError.
// Each load runs in a child process (a death test expecting a clean exit), so that a crash fails
// this one test rather than the whole mesh_tests binary; under -DUSVS_SANITIZE=ON the child's
// exit also runs LeakSanitizer, so a leak fails the test too.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_io.h"

namespace usvs::sim {
namespace {

std::string regression(const std::string& name) {
  return std::string(USVS_SOURCE_DIR) + "/tests/fuzz/regressions/" + name;
}

// Exit codes of the child: 0 InputError, 1 accepted (not expected for these files either),
// 2 another exception; a load that hangs is killed by SIGALRM after 10 s.
[[noreturn]] void load_and_exit(const std::string& file) {
  ::alarm(10);
  try {
    SlicingMesh mesh(load_mesh(file), file);
    std::exit(1);
  } catch (const InputError&) {
    std::exit(0);
  } catch (...) {
    std::exit(2);
  }
}

void expect_input_error(const std::string& name) {
  const std::string file = regression(name);
  EXPECT_EXIT(load_and_exit(file), ::testing::ExitedWithCode(0), "") << file;
}

// OFF face lines with NUL bytes: assimp 5.2's OFF importer yields faces that make
// TriangulateProcess.cpp:238 abort (ai_assert numOut != pMesh->mNumFaces).
TEST(MeshIoFuzzRegression, OffWithNulInFaceIsAnInputError) {
  expect_input_error("off_nul_in_face_triangulate_assert.off");
}

// OFF whose face lines run into OBJ text: SEGV inside assimp's OFF importer (Importer::ReadFile).
TEST(MeshIoFuzzRegression, OffWithGarbledFacesIsAnInputError) {
  expect_input_error("off_garbled_face_segv.off");
}

// OBJ with a face index past the vertices: assimp throws internally and leaks the partial scene
// (LeakSanitizer: ~1.5 KB in 6 allocations); the load itself is an InputError.
TEST(MeshIoFuzzRegression, ObjWithFaceIndexOutOfRangeIsAnInputError) {
  expect_input_error("obj_index_out_of_range_leak.obj");
}

// PLY whose binary garbage follows "end_header" on the same line: assimp's PLY importer never
// returns (killed after 120 s in a Release build).
TEST(MeshIoFuzzRegression, PlyWithGarbageAfterHeaderIsAnInputErrorAndReturns) {
  expect_input_error("ply_garbage_after_end_header_hang.ply");
}

// OFF whose header declares ~10^60 faces: assimp allocates the declared count up front (ASan:
// out of memory asking for 30 GB); refused from the header before assimp reads the file.
TEST(MeshIoFuzzRegression, OffWithHugeDeclaredCountIsAnInputError) {
  expect_input_error("off_huge_face_count_oom.off");
}

// The same with the counts glued to the keyword ("OFF2222 1999...922"): assimp reads them all
// the same and allocated 64 GB.
TEST(MeshIoFuzzRegression, OffWithCountsGluedToTheKeywordIsAnInputError) {
  expect_input_error("off_counts_glued_to_keyword_oom.off");
}

// And with no OFF keyword at all ("22224444444444 22223 2"): assimp takes the first line as the
// counts and asked for 27 GB.
TEST(MeshIoFuzzRegression, OffWithoutKeywordAndAHugeCountIsAnInputError) {
  expect_input_error("off_without_keyword_huge_count_oom.off");
}

// PLY whose face line reads "s 0 3 2" (a letter for the index count): validation passes it and
// aiProcess_Triangulate aborts (TriangulateProcess.cpp:238), so polygons are split by usvs.
TEST(MeshIoFuzzRegression, PlyWithALetterForTheIndexCountIsAnInputError) {
  expect_input_error("ply_letter_index_count_triangulate_assert.ply");
}

}  // namespace
}  // namespace usvs::sim
