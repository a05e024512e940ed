// libFuzzer harness for the mesh boundary: the input bytes become a mesh file (the first byte picks
// the extension: .stl, .obj, .ply, .off), read by usvs::sim::load_mesh and validated by SlicingMesh.
// usvs::InputError is the only acceptable failure; any other exception, a crash or a sanitizer
// report is a finding. Build: CC=clang CXX=clang++ cmake -S . -B build-fuzz -DUSVS_FUZZ=ON
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_io.h"

namespace {

std::string temp_base() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/usvs_fuzz_mesh_" + std::to_string(::getpid());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {".stl", ".obj", ".ply", ".off"};
  static const std::string base = temp_base();
  const std::string path = base + kExtensions[data[0] % 4];
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    usvs::sim::TriangleMesh mesh = usvs::sim::load_mesh(path);
    const usvs::sim::SlicingMesh slicing(std::move(mesh), path);
    (void)slicing.volume();
  } catch (const usvs::InputError&) {
    // The documented failure for bad input.
  }
  std::remove(path.c_str());
  return 0;
}
