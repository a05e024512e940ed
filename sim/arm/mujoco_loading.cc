#include "sim/arm/mujoco_loading.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/core/input_error.h"

namespace usvs::sim::mujoco_loading {
namespace {

// The file name under which the MJCF asset mesh "object" expects the object (see scenes/arm.xml).
constexpr char kObjectFile[] = "object.stl";

// MuJoCo's last warning text on this thread. MuJoCo's default handler prints it (and its
// default error handler exits), which a batch of parallel episodes must never do.
thread_local std::string t_last_warning;

void throw_mujoco_error(const char* message) {
  throw std::runtime_error(std::string("MuJoCo error: ") + message);
}

void record_mujoco_warning(const char* message) { t_last_warning = message; }

// Owns an mjVFS (2 MB, too large for the stack) and the files in it.
struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

// Reads a whole file; empty when it cannot be read.
std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return in ? text.str() : std::string();
}

// Puts `size` bytes at `data` in the VFS under `name` (matched without its directory).
void add_vfs_file(mjVFS* vfs, const std::string& name, const void* data, size_t size) {
  if (mj_makeEmptyFileVFS(vfs, name.c_str(), static_cast<int>(size)) != 0) {
    throw std::runtime_error("MuJoCo VFS: could not create " + name);
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs, name.c_str())], data, size);
}

}  // namespace

const char kExpectedModel[] = "a MuJoCo 2.2 MJCF model with site 'probe' and six hinge joints";

std::string& last_warning() { return t_last_warning; }

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = record_mujoco_warning;
  });
}

std::string one_line(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::vector<char> binary_stl(const TriangleMesh& mesh) {
  static_assert(std::endian::native == std::endian::little, "binary STL needs little-endian");
  const auto n_vertices = static_cast<int>(mesh.vertices.size());
  std::vector<char> out(84 + 50 * mesh.faces.size(), 0);
  const auto n_faces = static_cast<std::uint32_t>(mesh.faces.size());
  std::memcpy(out.data() + 80, &n_faces, 4);
  char* p = out.data() + 84;
  for (const auto& f : mesh.faces) {
    for (int k : f) {
      if (k < 0 || k >= n_vertices) {
        throw std::invalid_argument("object mesh: face index " + std::to_string(k) +
                                    " outside [0, " + std::to_string(n_vertices) + ")");
      }
    }
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    float values[12];
    for (int i = 0; i < 3; ++i) {
      values[i] = static_cast<float>(n[i]);
      values[3 + i] = static_cast<float>(a[i]);
      values[6 + i] = static_cast<float>(b[i]);
      values[9 + i] = static_cast<float>(c[i]);
    }
    std::memcpy(p, values, sizeof(values));
    p += 50;  // 48 bytes of floats and a zero attribute count
  }
  return out;
}

std::string with_visual_geoms_discarded(const std::string& text) {
  size_t at = 0;
  while ((at = text.find('<', at)) != std::string::npos) {
    const auto skip_to = [&](const char* end) {
      const size_t found = text.find(end, at);
      at = found == std::string::npos ? text.size() : found + std::strlen(end);
    };
    if (text.compare(at, 4, "<!--") == 0) skip_to("-->");
    else if (text.compare(at, 2, "<?") == 0) skip_to("?>");
    else if (text.compare(at, 2, "<!") == 0) skip_to(">");
    else break;
  }
  if (at == std::string::npos || text.compare(at, 7, "<mujoco") != 0) return {};
  const size_t root_end = text.find('>', at);
  if (root_end == std::string::npos || text[root_end - 1] == '/') return {};
  return text.substr(0, root_end + 1) + "<compiler discardvisual=\"true\"/>" +
         text.substr(root_end + 1);
}

mjModel_* load_with_object(const std::string& mjcf_path, const TriangleMesh& object, bool discard_visual) {
  // MuJoCo's STL reader takes 1 to 200000 faces; its own message would name a file that is not
  // on disk.
  if (object.faces.empty() || object.faces.size() > 200000) {
    throw InputError(mjcf_path, "object mesh", std::to_string(object.faces.size()) + " faces",
                     "1 to 200000 faces (MuJoCo 2.2's STL limit)");
  }
  const std::vector<char> stl = binary_stl(object);
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  // MuJoCo 2.2 matches VFS files by their name without directory (case-insensitive), so the
  // mesh file "object.stl" resolves here whatever the MJCF's directory or meshdir.
  add_vfs_file(vfs.get(), kObjectFile, stl.data(), stl.size());
  if (discard_visual) {
    const std::string text = with_visual_geoms_discarded(read_text(mjcf_path));
    const std::string name = std::filesystem::path(mjcf_path).filename().string();
    if (text.empty()) return nullptr;
    char ignored[1024] = "";
    try {
      // Throws when the name clashes with the mesh's (VFS names compare case-insensitively).
      add_vfs_file(vfs.get(), name, text.data(), text.size());
      return mj_loadXML(mjcf_path.c_str(), vfs.get(), ignored, sizeof(ignored));
    } catch (const std::runtime_error&) {
      return nullptr;
    }
  }

  char error[1024] = "";
  t_last_warning.clear();
  mjModel* model = nullptr;
  try {
    model = mj_loadXML(mjcf_path.c_str(), vfs.get(), error, sizeof(error));
  } catch (const std::runtime_error& e) {
    throw InputError(mjcf_path, "mjcf", one_line(e.what()), kExpectedModel);
  }
  if (!model) {
    std::string message = error[0] ? error : t_last_warning;
    if (message.empty()) message = "MuJoCo could not load the model";
    throw InputError(mjcf_path, "mjcf", one_line(message), kExpectedModel);
  }
  return model;
}

bool same_dynamics(const mjModel_* full, const mjModel_* dynamics) {
  const mjModel* a = full;
  const mjModel* b = dynamics;
  auto same = [](const auto* x, const auto* y, int n) { return std::equal(x, x + n, y); };
  const bool inert = a->npair == 0 && a->nsensor == 0 && a->ntendon == 0 &&
                     a->opt.density == 0 && a->opt.viscosity == 0;
  // Geoms left in the twin collide, and contacts are listed in geom order, which the discarded
  // geoms would shift: so either contacts are off, or the twin has no geom left.
  const bool no_contacts = (a->opt.disableflags & mjDSBL_CONTACT) || b->ngeom == 0;
  const bool sizes = a->nq == b->nq && a->nv == b->nv && a->nu == b->nu && a->nbody == b->nbody &&
                     a->njnt == b->njnt && a->nsite == b->nsite && a->nkey == b->nkey &&
                     a->neq == b->neq && a->npair == b->npair && a->nsensor == b->nsensor &&
                     a->ntendon == b->ntendon && a->nnumericdata == b->nnumericdata &&
                     a->nstack == b->nstack && a->njmax == b->njmax && a->nconmax == b->nconmax;
  if (!inert || !no_contacts || !sizes) return false;
  return std::memcmp(&a->opt, &b->opt, sizeof(mjOption)) == 0 &&
         same(a->body_parentid, b->body_parentid, a->nbody) &&
         same(a->body_pos, b->body_pos, 3 * a->nbody) &&
         same(a->body_quat, b->body_quat, 4 * a->nbody) &&
         same(a->body_ipos, b->body_ipos, 3 * a->nbody) &&
         same(a->body_iquat, b->body_iquat, 4 * a->nbody) &&
         same(a->body_mass, b->body_mass, a->nbody) &&
         same(a->body_inertia, b->body_inertia, 3 * a->nbody) &&
         same(a->jnt_type, b->jnt_type, a->njnt) && same(a->jnt_bodyid, b->jnt_bodyid, a->njnt) &&
         same(a->jnt_pos, b->jnt_pos, 3 * a->njnt) && same(a->jnt_axis, b->jnt_axis, 3 * a->njnt) &&
         same(a->jnt_range, b->jnt_range, 2 * a->njnt) &&
         same(a->jnt_limited, b->jnt_limited, a->njnt) &&
         same(a->jnt_stiffness, b->jnt_stiffness, a->njnt) &&
         same(a->qpos0, b->qpos0, a->nq) && same(a->qpos_spring, b->qpos_spring, a->nq) &&
         same(a->dof_armature, b->dof_armature, a->nv) &&
         same(a->dof_damping, b->dof_damping, a->nv) &&
         same(a->dof_frictionloss, b->dof_frictionloss, a->nv) &&
         same(a->actuator_trntype, b->actuator_trntype, a->nu) &&
         same(a->actuator_trnid, b->actuator_trnid, 2 * a->nu) &&
         same(a->actuator_gear, b->actuator_gear, 6 * a->nu) &&
         same(a->actuator_gainprm, b->actuator_gainprm, mjNGAIN * a->nu) &&
         same(a->actuator_biasprm, b->actuator_biasprm, mjNBIAS * a->nu) &&
         same(a->actuator_ctrlrange, b->actuator_ctrlrange, 2 * a->nu) &&
         same(a->actuator_ctrllimited, b->actuator_ctrllimited, a->nu) &&
         same(a->site_bodyid, b->site_bodyid, a->nsite) &&
         same(a->site_pos, b->site_pos, 3 * a->nsite) &&
         same(a->site_quat, b->site_quat, 4 * a->nsite) &&
         same(a->key_qpos, b->key_qpos, a->nkey * a->nq) &&
         same(a->numeric_data, b->numeric_data, a->nnumericdata);
}

}  // namespace usvs::sim::mujoco_loading
