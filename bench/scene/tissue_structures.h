// Other tissues in a B-mode scene's image (sensing.bmode.structures): a vessel, a rib, a gas
// pocket beside the organ, each a closed mesh placed in the object frame with its own tissue
// (sim/imaging/bmode_parameters.h: a preset such as "bone", or its three properties). The B-mode
// image shows them (speckle, specular boundaries, the shadow behind a strong reflector); the
// servo's geometry (the target's section, binary images, the arm's collision body) is the object's
// alone. A structure moves with the object.
//
//   {"name": "rib", "shape": "cylinder", "size_mm": [6, 4, 160], "pose": [tx, ty, tz, rx, ry, rz],
//    "tissue": "bone"}
//   {"shape": "ellipsoid", "size_mm": [8, 5, 5], "pose": [...], "tissue": "gas"}
//   {"mesh": "vessel.stl", "mesh_scale": 0.001, "tissue": {"echogenicity": 0, "attenuation_db_cm_mhz": 0.18,
//    "impedance_mrayl": 1.61}}
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/scene/json_fields.h"
#include "sim/imaging/bmode_parameters.h"
#include "sim/mesh/mesh.h"

namespace usvs::bench {

enum class StructureShape { cylinder, ellipsoid, mesh };
const std::vector<std::string>& structure_shape_names();

struct TissueStructure {
  std::string name;
  StructureShape shape = StructureShape::cylinder;
  // cylinder: its two radii across (x, y) and its length along z; ellipsoid: its semi-axes [mm].
  Eigen::Vector3d size_mm{5, 5, 100};
  std::string mesh_path;  // shape mesh: the file (resolved against the scene's folder) ...
  double mesh_scale = 1;  // ... and its factor to metres
  // The structure's frame (the shape's centre and axes, the file's origin) in the object frame.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  sim::TissueProperties tissue = *sim::tissue_preset("soft_tissue");
};

// Reads `key` of the bmode block `bmode` (absent: none). Errors name the file, the element
// (sensing.bmode.structures[1].tissue) and what was expected.
std::vector<TissueStructure> read_tissue_structures(const JsonFields& bmode, const std::string& key,
                                                    const std::string& base_directory);
// The resolved list, as read_tissue_structures reads it back (tissues as their three numbers).
nlohmann::json tissue_structures_json(const std::vector<TissueStructure>& structures);
// The structure's closed, outward-oriented surface in the object frame [m].
sim::TriangleMesh structure_mesh(const TissueStructure& structure);

}  // namespace usvs::bench
