#include "sim/mesh/mesh_io.h"

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "sim/core/input_error.h"

namespace usvs::sim {
namespace {

std::string lowercase_extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string format_point(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out.precision(17);
  out << '(' << p.x() << ", " << p.y() << ", " << p.z() << ')';
  return out.str();
}

void require_readable_file(const std::string& path) {
  std::error_code error;
  const bool exists = std::filesystem::is_regular_file(path, error);
  if (!exists || !std::ifstream(path, std::ios::binary).is_open()) {
    throw InputError(path, "file", path, "an existing readable mesh file");
  }
}

}  // namespace

// assimp 5.2 allocates what an OFF or PLY header declares before reading a single element, so a
// header claiming 10^18 faces exhausts memory (found by fuzzing: "OFF\n4 3777...7 0"). Every
// declared element needs bytes in the file: an ASCII OFF vertex line at least 6 ("0 0 0\n"), a
// face line at least 8 ("3 0 1 2\n"), any PLY element at least 1. Counts that cannot fit are
// refused before assimp sees the file.
static void require_counts_fit(const std::string& path, const std::string& what, unsigned long long count,
                               unsigned long long bytes_each, std::uintmax_t file_size) {
  if (count <= file_size / bytes_each) return;
  throw InputError(path, "header", std::to_string(count) + " " + what,
                   "counts that fit in the file's " + std::to_string(file_size) + " bytes");
}

static bool parse_count(const std::string& token, unsigned long long& out) {
  if (token.empty() || !std::all_of(token.begin(), token.end(), [](unsigned char c) { return std::isdigit(c); }))
    return false;
  errno = 0;
  out = std::strtoull(token.c_str(), nullptr, 10);
  if (errno == ERANGE) out = std::numeric_limits<unsigned long long>::max();
  return true;
}

static void require_off_counts_fit(const std::string& path, std::uintmax_t file_size) {
  // The counts follow the OFF keyword, on its line or the next non-comment one. assimp reads
  // them even glued to the keyword ("OFF2222 1999...") and without any keyword at all (a .off
  // starting "22224444444444 22223"), both found by fuzzing: so every run of digits after the
  // keyword, or from the first non-blank line when there is none, counts.
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned long long> counts;
  bool header_seen = false;
  std::string line;
  for (int lines = 0; lines < 100 && counts.size() < 2 && std::getline(in, line); ++lines) {
    line = line.substr(0, line.find('#'));
    size_t from = 0;
    if (!header_seen) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      header_seen = true;
      const size_t keyword = line.find("OFF");
      if (keyword != std::string::npos) from = keyword + 3;
    }
    for (size_t i = from; i < line.size() && counts.size() < 2;) {
      if (!std::isdigit(static_cast<unsigned char>(line[i]))) { ++i; continue; }
      size_t j = i;
      while (j < line.size() && std::isdigit(static_cast<unsigned char>(line[j]))) ++j;
      unsigned long long value = 0;
      parse_count(line.substr(i, j - i), value);
      counts.push_back(value);
      i = j;
    }
  }
  if (counts.size() > 0) require_counts_fit(path, "vertices", counts[0], 6, file_size);
  if (counts.size() > 1) require_counts_fit(path, "faces", counts[1], 8, file_size);
}

// One pass over a PLY header, before assimp sees the file. assimp 5.2's PLY reader never returns
// on a header whose last line is not exactly "end_header" (found by fuzzing: "end_headerA0..."),
// and it allocates the declared element counts up front, so both are checked here. Elements are
// counted up to the first line that starts like "end_header".
static void require_sound_ply_header(const std::string& path, std::uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool counting = true;
  for (int lines = 0; lines < 10000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "end_header") return;
    if (line.rfind("end_header", 0) == 0) counting = false;
    if (!counting) continue;
    std::istringstream words(line);
    std::string keyword, name, count_text;
    words >> keyword >> name >> count_text;
    unsigned long long count = 0;
    if (keyword == "element" && parse_count(count_text, count)) require_counts_fit(path, name + " elements", count, 1, file_size);
  }
  throw InputError(path, "header", "no 'end_header' line", "a PLY header ending in an 'end_header' line");
}

namespace {

constexpr std::uintmax_t kStlHeaderBytes = 84, kStlFaceBytes = 50;

// A binary STL is an 80-byte header, a 32-bit face count and 50 bytes a face; its size says so
// exactly. (The header may begin "solid" like an ASCII file's, so the text cannot tell.)
bool is_binary_stl(const std::string& path, std::uintmax_t file_size) {
  if (file_size < kStlHeaderBytes) return false;
  std::ifstream in(path, std::ios::binary);
  unsigned char count_bytes[4] = {};
  in.seekg(80);
  if (!in.read(reinterpret_cast<char*>(count_bytes), 4)) return false;
  const std::uint32_t count = static_cast<std::uint32_t>(count_bytes[0]) | static_cast<std::uint32_t>(count_bytes[1]) << 8 |
                              static_cast<std::uint32_t>(count_bytes[2]) << 16 | static_cast<std::uint32_t>(count_bytes[3]) << 24;
  return file_size == kStlHeaderBytes + kStlFaceBytes * static_cast<std::uintmax_t>(count);
}

float little_endian_float(const unsigned char* p) {
  const std::uint32_t bits = static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                             static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
  float value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

// Binary STL read directly and welded while streaming, a block of faces at a time: assimp would
// hold the file, its own copy of every corner and the unwelded soup (about 360 bytes a face in
// all); this holds the welded mesh and a 3 MB block. Corners are numbered as assimp numbers them
// (face f's corner k is vertex 3f + k) so that both readers name a bad vertex alike.
TriangleMesh read_binary_stl(const std::string& path, const MeshLoadOptions& options, std::uintmax_t file_size) {
  const auto face_count = static_cast<std::size_t>((file_size - kStlHeaderBytes) / kStlFaceBytes);
  if (face_count == 0) throw InputError(path, "faces", "0", "a mesh with at least one triangle");
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(kStlHeaderBytes));
  // A closed mesh has about half as many vertices as faces.
  VertexWelder welder(options.weld_tolerance, face_count / 2 + 8);
  TriangleMesh mesh;
  mesh.faces.reserve(face_count);
  constexpr std::size_t kBlockFaces = 65536;
  std::vector<unsigned char> block(kBlockFaces * kStlFaceBytes);
  for (std::size_t first = 0; first < face_count; first += kBlockFaces) {
    const std::size_t count = std::min(kBlockFaces, face_count - first);
    if (!in.read(reinterpret_cast<char*>(block.data()), static_cast<std::streamsize>(count * kStlFaceBytes)))
      throw InputError(path, "file", "truncated", "a binary STL of " + std::to_string(face_count) + " faces");
    for (std::size_t f = 0; f < count; ++f) {
      const unsigned char* record = block.data() + f * kStlFaceBytes + 12;  // after the stored normal
      std::array<int, 3> face{};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p(options.scale * static_cast<double>(little_endian_float(record + 12 * k)),
                                options.scale * static_cast<double>(little_endian_float(record + 12 * k + 4)),
                                options.scale * static_cast<double>(little_endian_float(record + 12 * k + 8)));
        if (!p.allFinite())
          throw InputError(path, "vertex " + std::to_string(3 * (first + f) + k), format_point(p), "finite coordinates");
        face[k] = welder.add(p);
      }
      append_unless_collapsed(face, mesh.faces);
    }
  }
  mesh.vertices = welder.take_vertices();
  mesh.faces.shrink_to_fit();
  return mesh;
}

}  // namespace

TriangleMesh load_mesh(const std::string& path, const MeshLoadOptions& options) {
  if (!std::isfinite(options.scale) || options.scale <= 0) {
    throw InputError(path, "mesh-scale", InputError::number(options.scale), "a finite number > 0");
  }
  const std::string extension = lowercase_extension(path);
  if (extension != ".stl" && extension != ".obj" && extension != ".ply" && extension != ".off") {
    throw InputError(path, "extension", extension.empty() ? "(none)" : extension,
                     "one of .stl, .obj, .ply, .off");
  }
  require_readable_file(path);

  const std::string no_faces_expected = "a mesh with at least one triangle";
  if (std::filesystem::file_size(path) == 0) {
    throw InputError(path, "faces", "0 (empty file)", no_faces_expected);
  }

  const std::uintmax_t file_size = std::filesystem::file_size(path);
  if (extension == ".stl" && is_binary_stl(path, file_size)) return read_binary_stl(path, options, file_size);
  if (extension == ".ply") require_sound_ply_header(path, std::filesystem::file_size(path));
  if (extension == ".off") require_off_counts_fit(path, std::filesystem::file_size(path));

  Assimp::Importer importer;
  // Validation only: assimp's aiProcess_JoinIdenticalVertices silently merges a NaN vertex into a
  // finite one, hiding the defect, so vertices are checked raw and welded by weld_vertices; no
  // other step is wanted either, since any could move or remove geometry. Polygons are split
  // here, not by aiProcess_Triangulate: fuzzing found OFF and PLY faces (NUL bytes, a letter for
  // the index count) that validation passes and that make Triangulate abort on an assertion.
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    // Validation refuses a scene with no geometry; say so as plainly as for any empty mesh.
    if (std::string(importer.GetErrorString()).find("contains no vertices") != std::string::npos)
      throw InputError(path, "faces", "0", no_faces_expected);
    throw InputError(path, "file", std::string("unreadable (") + importer.GetErrorString() + ")",
                     "a valid STL, OBJ, PLY or OFF mesh file");
  }

  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& part = *scene->mMeshes[m];
    const int offset = static_cast<int>(mesh.vertices.size());
    for (unsigned v = 0; v < part.mNumVertices; ++v) {
      const aiVector3D& p = part.mVertices[v];
      mesh.vertices.emplace_back(options.scale * static_cast<double>(p.x),
                                 options.scale * static_cast<double>(p.y),
                                 options.scale * static_cast<double>(p.z));
    }
    // Points and lines bound no volume and are ignored. A polygon is split into the fan of
    // triangles (0, k, k + 1) around its first vertex: exact for convex faces (the quads and
    // n-gons mesh tools write); a concave face would need ear clipping.
    for (unsigned f = 0; f < part.mNumFaces; ++f) {
      const aiFace& face = part.mFaces[f];
      if (face.mNumIndices < 3 || face.mIndices == nullptr) continue;
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        if (face.mIndices[k] >= part.mNumVertices) {
          throw InputError(path, "face " + std::to_string(f), "vertex index " + std::to_string(face.mIndices[k]),
                           "indices below the " + std::to_string(part.mNumVertices) + " vertices");
        }
      }
      for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
        mesh.faces.push_back({offset + static_cast<int>(face.mIndices[0]),
                              offset + static_cast<int>(face.mIndices[k]),
                              offset + static_cast<int>(face.mIndices[k + 1])});
      }
    }
  }
  if (mesh.faces.empty()) throw InputError(path, "faces", "0", no_faces_expected);
  // Checked after scaling, so that a scale overflowing a coordinate is caught too.
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (!mesh.vertices[v].allFinite()) {
      throw InputError(path, "vertex " + std::to_string(v), format_point(mesh.vertices[v]),
                       "finite coordinates");
    }
  }
  return weld_vertices(mesh, options.weld_tolerance);
}

SlicingMesh load_slicing_mesh(const std::string& path, const MeshLoadOptions& options) {
  return SlicingMesh(load_mesh(path, options), path);
}

void save_mesh(const TriangleMesh& mesh, const std::string& path) {
  const std::string extension = lowercase_extension(path);
  // "objnomtl": a bare mesh has no material worth a separate .mtl file next to the output.
  const char* format = extension == ".stl"   ? "stlb"
                       : extension == ".obj" ? "objnomtl"
                       : extension == ".ply" ? "plyb"
                                             : nullptr;
  if (format == nullptr) {
    // assimp has an OFF importer but no OFF exporter.
    throw InputError(path, "extension", extension.empty() ? "(none)" : extension,
                     "one of .stl, .obj, .ply (formats usvs can write)");
  }

  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode();
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh*[1]{new aiMesh()};
  aiMesh& out = *scene->mMeshes[0];
  out.mMaterialIndex = 0;
  out.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out.mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  out.mVertices = new aiVector3D[mesh.vertices.size()];
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Eigen::Vector3d& p = mesh.vertices[v];
    out.mVertices[v] = aiVector3D(static_cast<ai_real>(p.x()), static_cast<ai_real>(p.y()),
                                  static_cast<ai_real>(p.z()));
  }
  out.mNumFaces = static_cast<unsigned>(mesh.faces.size());
  out.mFaces = new aiFace[mesh.faces.size()];
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    aiFace& face = out.mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) face.mIndices[k] = static_cast<unsigned>(mesh.faces[f][k]);
  }

  Assimp::Exporter exporter;
  if (exporter.Export(scene.get(), format, path) != aiReturn_SUCCESS) {
    throw InputError(path, "file", std::string("not written (") + exporter.GetErrorString() + ")",
                     "a writable path");
  }
}

}  // namespace usvs::sim
