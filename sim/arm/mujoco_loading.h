// Loading the arm's MJCF with the object's mesh into MuJoCo (sim/arm/arm.cc's model): the object
// as an in-memory STL in MuJoCo's virtual file system, a second copy of the model without its
// visual geoms for stepping (when it moves the arm identically), and MuJoCo's error and warning
// handlers turned into exceptions and a per-thread message. MuJoCo's model type is only forward
// declared here: mujoco/mujoco.h stays in the .cc files.
#pragma once

#include <string>
#include <vector>

#include "sim/mesh/mesh.h"

struct mjModel_;

namespace usvs::sim::mujoco_loading {

// What a model that cannot serve the arm was expected to be (the errors' "expected" part).
extern const char kExpectedModel[];

// MuJoCo's errors throw std::runtime_error and its warnings are recorded in last_warning()
// (its default handlers print, and its error handler exits: a batch of parallel episodes must
// never do either). Idempotent.
void install_handlers();
// This thread's last MuJoCo warning text (cleared by its readers before a call).
std::string& last_warning();

// MuJoCo's messages span several lines; an InputError is one line.
std::string one_line(const std::string& text);

// Binary STL (little-endian floats, which is what MuJoCo's loader reads): 84 bytes of header and
// count, then 50 bytes a face. Throws std::invalid_argument for a face index outside the vertices.
std::vector<char> binary_stl(const TriangleMesh& mesh);

// The MJCF text with <compiler discardvisual="true"/> as the first child of its root, which makes
// MuJoCo drop every geom that neither collides nor has a contact pair (contype = conaffinity = 0:
// in usvs's scene, all of them). Empty when the text has no <mujoco> root to put it in.
std::string with_visual_geoms_discarded(const std::string& text);

// Loads the MJCF at `mjcf_path` with the object mesh (MuJoCo's STL reader: 1 to 200000 faces),
// throwing InputError naming the file. With `discard_visual`, the file's text goes through
// with_visual_geoms_discarded and MuJoCo reads it from the VFS, under the file's own name so that
// relative asset paths still resolve from its directory; nullptr when that text cannot be made or
// does not load (the caller then keeps the full model). The caller owns the model (mj_deleteModel).
mjModel_* load_with_object(const std::string& mjcf_path, const TriangleMesh& object, bool discard_visual = false);

// True when stepping `dynamics` moves the arm exactly as stepping `full` would. Geoms act on the
// motion only through contacts (a discarded geom never collides, but an explicit contact pair
// could name one, and the ones left are ordered by geom id), sensors, tendon wrapping, fluid
// forces and the inertia MuJoCo infers from them at compile time; so both must have none of the
// first four, and the same bodies, inertias, joints, dofs, actuators, sites, keyframes, options
// and buffer sizes.
bool same_dynamics(const mjModel_* full, const mjModel_* dynamics);

}  // namespace usvs::sim::mujoco_loading
