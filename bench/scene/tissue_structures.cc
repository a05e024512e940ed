#include "bench/scene/tissue_structures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "servo/se3.h"
#include "sim/core/input_error.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::bench {

namespace {

std::string preset_list() {
  std::string out;
  for (const std::string& name : sim::tissue_preset_names()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// "bone" (a preset), or an object of the three properties (each defaulting to soft tissue's).
sim::TissueProperties read_tissue(const JsonFields& element, const std::string& key) {
  const nlohmann::json* value = element.value(key);
  if (!value) throw InputError(element.file(), element.field(key), "", "a tissue: a preset (" + preset_list() + ") or its properties");
  if (value->is_string()) {
    const std::optional<sim::TissueProperties> preset = sim::tissue_preset(value->get<std::string>());
    if (!preset) throw InputError(element.file(), element.field(key), value->dump(), "one of the tissue presets: " + preset_list());
    return *preset;
  }
  if (!value->is_object())
    throw InputError(element.file(), element.field(key), value->dump(), "a tissue preset's name (" + preset_list() +
                                                                            ") or {echogenicity, attenuation_db_cm_mhz, impedance_mrayl}");
  const JsonFields t(*value, element.file(), element.field(key));
  sim::TissueProperties tissue = *sim::tissue_preset("soft_tissue");
  tissue.echogenicity = t.number("echogenicity", tissue.echogenicity, 0, 100);
  tissue.attenuation_db_cm_mhz = t.number("attenuation_db_cm_mhz", tissue.attenuation_db_cm_mhz, 0, 50);
  tissue.impedance_mrayl = t.number("impedance_mrayl", tissue.impedance_mrayl, 1e-5, 100, true);
  t.finish();
  return tissue;
}

}  // namespace

const std::vector<std::string>& structure_shape_names() {
  static const std::vector<std::string> names{"cylinder", "ellipsoid", "mesh"};
  return names;
}

std::vector<TissueStructure> read_tissue_structures(const JsonFields& bmode, const std::string& key,
                                                    const std::string& base_directory) {
  std::vector<TissueStructure> out;
  const nlohmann::json* list = bmode.value(key);
  if (!list || list->is_null()) return out;
  if (!list->is_array())
    throw InputError(bmode.file(), bmode.field(key), list->dump(), "a list of structures ({\"shape\", \"size_mm\", \"pose\", \"tissue\"})");
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string path = bmode.field(key) + "[" + std::to_string(i) + "]";
    const JsonFields e((*list)[i], bmode.file(), path);
    TissueStructure s;
    s.name = e.text("name", "structure " + std::to_string(i));
    const std::string shape = e.choice("shape", e.has("mesh") ? "mesh" : "cylinder", structure_shape_names());
    s.shape = static_cast<StructureShape>(std::find(structure_shape_names().begin(), structure_shape_names().end(), shape) -
                                          structure_shape_names().begin());
    if (s.shape == StructureShape::mesh) {
      const std::string written = e.text("mesh", "");
      if (written.empty()) throw InputError(bmode.file(), path + ".mesh", "\"\"", "a mesh file path (shape \"mesh\")");
      const std::filesystem::path p(written);
      // Absolute: the resolved scene names a file that any folder reads back.
      s.mesh_path = std::filesystem::absolute(p.is_absolute() ? p : std::filesystem::path(base_directory) / p).lexically_normal().string();
      if (!std::filesystem::is_regular_file(s.mesh_path))
        throw InputError(bmode.file(), path + ".mesh", "\"" + written + "\"", "an existing mesh file (not found at " + s.mesh_path + ")");
      s.mesh_scale = e.number("mesh_scale", 1.0, 0, 1e6, true);
    } else {
      const std::vector<double> size = e.numbers("size_mm", {s.size_mm.x(), s.size_mm.y(), s.size_mm.z()}, 3);
      for (int k = 0; k < 3; ++k)
        if (!(size[k] > 0 && size[k] <= 2000))
          throw InputError(bmode.file(), path + ".size_mm", nlohmann::json(size).dump(),
                           "three sizes in (0, 2000] mm (cylinder: radii across and length; ellipsoid: semi-axes)");
      s.size_mm = Eigen::Vector3d(size[0], size[1], size[2]);
    }
    const std::vector<double> pose = e.numbers("pose", {0, 0, 0, 0, 0, 0}, 6);
    s.pose = servo::pose_from_vector(Eigen::Map<const servo::Vector6d>(pose.data()));
    if (Eigen::Vector3d(pose[0], pose[1], pose[2]).norm() > 5)
      throw InputError(bmode.file(), path + ".pose", nlohmann::json(pose).dump(),
                       "metres and radians in the object frame (these look like millimetres: divide t by 1000)");
    s.tissue = read_tissue(e, "tissue");
    e.finish();
    out.push_back(s);
  }
  return out;
}

nlohmann::json tissue_structures_json(const std::vector<TissueStructure>& structures) {
  nlohmann::json out = nlohmann::json::array();
  for (const TissueStructure& s : structures) {
    nlohmann::json j = {{"name", s.name}, {"shape", structure_shape_names()[static_cast<int>(s.shape)]}};
    if (s.shape == StructureShape::mesh) j["mesh"] = s.mesh_path, j["mesh_scale"] = s.mesh_scale;
    else j["size_mm"] = {s.size_mm.x(), s.size_mm.y(), s.size_mm.z()};
    const servo::Vector6d v = servo::pose_to_vector(s.pose);
    j["pose"] = std::vector<double>(v.data(), v.data() + 6);
    j["tissue"] = {{"echogenicity", s.tissue.echogenicity},
                   {"attenuation_db_cm_mhz", s.tissue.attenuation_db_cm_mhz},
                   {"impedance_mrayl", s.tissue.impedance_mrayl}};
    out.push_back(j);
  }
  return out;
}

sim::TriangleMesh structure_mesh(const TissueStructure& s) {
  sim::TriangleMesh mesh;
  const Eigen::Vector3d size = s.size_mm * 1e-3;
  switch (s.shape) {
    case StructureShape::cylinder: {
      // About 0.5 mm facets around (the inscribed polygon's area deficit (2 pi / N)^2 / 6: 0.1 % at a
      // 6 mm radius) and 5 mm rings along.
      const int segments = std::clamp(static_cast<int>(std::ceil(2 * std::numbers::pi * size.head<2>().maxCoeff() / 5e-4)), 24, 512);
      const int rings = std::clamp(static_cast<int>(std::ceil(size.z() / 5e-3)), 1, 400);
      mesh = sim::make_elliptic_cylinder(size.x(), size.y(), size.z(), segments, rings);
      break;
    }
    case StructureShape::ellipsoid: mesh = sim::make_ellipsoid(size.x(), size.y(), size.z(), 4); break;
    case StructureShape::mesh: mesh = sim::load_mesh(s.mesh_path, {.scale = s.mesh_scale}); break;
  }
  for (Eigen::Vector3d& v : mesh.vertices) v = s.pose * v;
  return mesh;
}

}  // namespace usvs::bench
