// The probe-carrying arm in MuJoCo: a read-only ArmModel (the mjModel, shared by every episode
// and thread) and a mutable ArmState (one mjData, one episode). MuJoCo types stay inside arm.cc.
//
// Frames: {W} world (MuJoCo's), {O} object (the mesh frame; fixed in the world), {S} probe frame
// = the MJCF site "probe" at the image-plane origin: z normal to the image plane, y the depth
// direction into the tissue, x lateral (shared/method.md). Twists are body twists of {S}:
// v = (vx vy vz wx wy wz) in the probe frame, m/s and rad/s.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "servo/se3.h"
#include "sim/mesh/mesh.h"

namespace usvs::sim {

struct ArmConfig {
  double physics_dt = 0.002;        // s; MuJoCo timestep (500 Hz)
  bool kinematic = false;           // true: joints follow the command exactly, no dynamics
  double dls_damping = 1e-3;        // damping of the DLS pseudo-inverse of the probe Jacobian
  double joint_kp = 0;              // PD gains of the joint tracking loop (0 = model default)
  double joint_kd = 0;
  bool gravity = true;
  // Step a twin of the model without its visual geoms when that provably changes nothing in the
  // motion (see ArmModel::steps_without_visual_geoms); false steps the full model.
  bool discard_visual_geoms = true;
};

// What went wrong during a step; all false while the arm behaves.
struct ArmFaults {
  bool joint_limit = false;       // a joint reference reached its limit (the command was clipped)
  bool unstable = false;          // MuJoCo warned of instability or the state became non-finite
  std::string detail;             // which joint / which warning, for the episode's reason
  bool any() const { return joint_limit || unstable; }
};

class ArmModel {
 public:
  // Builds the model from the MJCF file at `mjcf_path` with the object mesh (object frame, metres)
  // placed at X_WO. The MJCF's mesh asset for the object names the file "object.stl": the mesh is
  // handed to MuJoCo under that name in memory (MuJoCo 2.2 loads at most 200000 faces). Throws
  // usvs::InputError naming the MJCF file when it does not load or lacks the site "probe", six
  // limited hinge joints with a motor each, or a body "object" fixed in the world.
  ArmModel(const std::string& mjcf_path, const TriangleMesh& object, const ArmConfig& config);
  ~ArmModel();
  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  int dof() const;                              // 6
  const ArmConfig& config() const;
  Eigen::Isometry3d object_pose_world() const;  // X_WO, from the MJCF body "object"
  // Faces of the object mesh MuJoCo holds (the renderer draws): at most 200,000, MuJoCo 2.2's
  // STL limit, so a larger object comes as its simplified copy (sim/mesh/mesh_simplify.h).
  int object_face_count() const;
  Eigen::VectorXd home_positions() const;       // the MJCF keyframe "home" (or qpos0)
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  // The opaque MuJoCo model, for the renderer only (const mjModel*): the full scene.
  const void* mujoco_model() const;
  // The opaque model every ArmState steps (const mjModel*), for benchmarks: the full model, or its
  // twin without visual geoms (the same MJCF compiled with discardvisual) when that twin has the
  // same bodies, inertias, joints, actuators, sites and options and no contact pairs, sensors,
  // tendons or fluid forces through which a geom could act. For our scene it drops all 27 geoms:
  // MuJoCo would otherwise compute each one's pose at every physics step.
  const void* mujoco_dynamics_model() const;
  bool steps_without_visual_geoms() const;

 private:
  friend class ArmState;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ArmState {
 public:
  explicit ArmState(const ArmModel& model);
  // Back to the state the constructor leaves, without allocating (time 0, at rest at home): an
  // episode's reset.
  void reset();
  ~ArmState();
  ArmState(ArmState&&) noexcept;
  ArmState(const ArmState&) = delete;

  // Teleports the arm (zero velocity) so that the probe pose is X_WS, by damped least-squares
  // inverse kinematics from the current configuration. Returns the final pose error norm
  // (position in m + rotation in rad); < 1e-9 when reached.
  double teleport_to(const Eigen::Isometry3d& X_WS);
  void set_joint_positions(const Eigen::VectorXd& q);

  // Sets the probe body twist the controller tracks from now on (probe frame). Throws
  // std::invalid_argument when it is not finite.
  void command_twist(const servo::Vector6d& v_S);
  // Advances the physics by `duration` seconds (a whole number of physics steps). Returns the
  // faults raised meanwhile; on a fault the command is set to zero.
  ArmFaults advance(double duration);

  double time() const;
  Eigen::VectorXd joint_positions() const;
  Eigen::VectorXd joint_velocities() const;
  // The simulated probe pose (truth): forward kinematics of the simulated joints.
  Eigen::Isometry3d probe_pose_world() const;
  // The probe's achieved body twist (probe frame), from the simulated joint velocities.
  servo::Vector6d achieved_twist() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usvs::sim
