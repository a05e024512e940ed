#include "sim/arm/arm.h"

#include <mujoco/mujoco.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/arm/mujoco_loading.h"
#include "sim/core/input_error.h"

namespace usvs::sim {
namespace {

using mujoco_loading::kExpectedModel;
using mujoco_loading::last_warning;
using mujoco_loading::one_line;

using servo::Matrix6d;
using servo::Vector6d;

constexpr int kDof = 6;
// Gains of the computed-torque joint loop when neither the config nor the MJCF (custom numeric
// joint_kp / joint_kd) sets them: 60 rad/s natural frequency, critically damped.
constexpr double kDefaultKp = 3600.0;
constexpr double kDefaultKd = 120.0;
// teleport_to: stop when the pose error (m + rad) is below this, or after this many iterations.
constexpr double kTeleportTolerance = 1e-10;
constexpr int kTeleportIterations = 200;
// Largest joint step of one IK iteration, so that a far target is approached, not jumped at.
constexpr double kTeleportMaxStep = 0.5;

constexpr std::array<const char*, mjNWARNING> kWarningNames = {
    "near-singular inertia (mjWARN_INERTIA)",
    "contact buffer full (mjWARN_CONTACTFULL)",
    "constraint buffer full (mjWARN_CNSTRFULL)",
    "visual geom buffer full (mjWARN_VGEOMFULL)",
    "bad qpos (mjWARN_BADQPOS)",
    "bad qvel (mjWARN_BADQVEL)",
    "bad qacc (mjWARN_BADQACC)",
    "bad ctrl (mjWARN_BADCTRL)"};

// Forward kinematics: body, joint and site frames, which is all that site_pose and
// ArmModel::Impl::probe_jacobian read. (The renderer and MuJoCo's own Jacobians need more;
// neither reads this data.)
void update_kinematics(const mjModel* m, mjData* d) { mj_kinematics(m, d); }

Eigen::Isometry3d site_pose(const mjData* d, int site) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
  X.translation() = Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * site);
  return X;
}

// Damped least squares: J^T (J J^T + lambda^2 I)^-1 v.
Vector6d damped_solve(const Matrix6d& J, const Vector6d& v, double lambda) {
  Matrix6d A = J * J.transpose();
  A.diagonal().array() += lambda * lambda;
  return J.transpose() * A.ldlt().solve(v);
}

// The body twist e with X * exp([e]) = target: the IK error in the probe frame, which is what
// the body Jacobian maps joint steps to.
Vector6d pose_residual(const Eigen::Isometry3d& X, const Eigen::Isometry3d& target) {
  return servo::twist_log(X.inverse() * target);
}

double pose_error_norm(const Eigen::Isometry3d& X, const Eigen::Isometry3d& target) {
  const servo::PoseError e = servo::pose_error(X, target);
  return e.position_norm() + e.rotation_norm();
}

std::string model_name(const mjModel* m, int type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name ? name : "#" + std::to_string(id);
}

void append_detail(ArmFaults& faults, const std::string& text) {
  if (!faults.detail.empty()) faults.detail += "; ";
  faults.detail += text;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct ArmModel::Impl {
  mjModel* model = nullptr;  // owned; never written after construction
  // Owned: the same MJCF with its visual geoms discarded, which steps ~13 % faster (MuJoCo
  // computes every geom's pose at every step) and moves the arm identically (same_dynamics).
  // nullptr when that cannot be shown for this MJCF: then the full model is stepped.
  mjModel* dynamics = nullptr;
  const mjModel* stepped() const { return dynamics ? dynamics : model; }

  // The body-frame Jacobian of the probe site in `d` (data of either model, after
  // update_kinematics): v_S = J_S qdot, with v_S = (R^T p_dot, R^T omega). Every joint is a hinge
  // (checked on load): joint j turns the probe about its world axis a_j through its anchor c_j,
  // so its column is (R^T a_j x (p - c_j), R^T a_j), or zero when the joint does not carry the
  // probe. This reads only mj_kinematics' frames, where mj_jacSite would also need mj_comPos'
  // com-based motions at every evaluation.
  Matrix6d probe_jacobian(const mjData* d) const {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_WS(d->site_xmat + 9 * site);
    const Eigen::Map<const Eigen::Vector3d> p(d->site_xpos + 3 * site);
    Matrix6d J = Matrix6d::Zero();
    for (int j = 0; j < kDof; ++j) {
      if (!carries_probe[j]) continue;
      const Eigen::Map<const Eigen::Vector3d> axis(d->xaxis + 3 * j), anchor(d->xanchor + 3 * j);
      const int column = model->jnt_dofadr[j];
      J.col(column).head<3>() = R_WS.transpose() * axis.cross(p - anchor);
      J.col(column).tail<3>() = R_WS.transpose() * axis;
    }
    return J;
  }
  std::string mjcf_path;
  ArmConfig config;
  int site = -1;
  std::array<bool, kDof> carries_probe{};  // joint j is on the chain from the world to the site
  std::array<int, kDof> actuator{};        // the motor driving joint j
  std::array<double, kDof> ctrl_per_nm{};  // control units per N m of joint torque
  double kp = 0, kd = 0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::VectorXd home, lower, upper;

  ~Impl() {
    if (model) mj_deleteModel(model);
    if (dynamics) mj_deleteModel(dynamics);
  }

  [[noreturn]] void reject(const std::string& value, const std::string& expected) const {
    throw InputError(mjcf_path, "mjcf", value, expected);
  }

  double custom_numeric(const char* name, double fallback) const {
    const int id = mj_name2id(model, mjOBJ_NUMERIC, name);
    if (id < 0) return fallback;
    if (model->numeric_size[id] < 1)
      reject(std::string("custom numeric '") + name + "' is empty", "one positive number");
    return model->numeric_data[model->numeric_adr[id]];
  }
};

ArmModel::ArmModel(const std::string& mjcf_path, const TriangleMesh& object,
                   const ArmConfig& config)
    : impl_(std::make_unique<Impl>()) {
  if (!(config.physics_dt > 0) || !std::isfinite(config.physics_dt)) {
    throw std::invalid_argument("ArmConfig.physics_dt = " + std::to_string(config.physics_dt) +
                                ": expected a finite number > 0");
  }
  if (!(config.dls_damping >= 0) || !(config.joint_kp >= 0) || !(config.joint_kd >= 0)) {
    throw std::invalid_argument("ArmConfig: dls_damping, joint_kp and joint_kd must be >= 0");
  }
  mujoco_loading::install_handlers();
  Impl& im = *impl_;
  im.mjcf_path = mjcf_path;
  im.config = config;
  im.model = mujoco_loading::load_with_object(mjcf_path, object);
  mjModel* m = im.model;

  im.site = mj_name2id(m, mjOBJ_SITE, "probe");
  if (im.site < 0) im.reject("no site 'probe'", kExpectedModel);
  bool six_hinges = m->njnt == kDof && m->nq == kDof && m->nv == kDof;
  for (int j = 0; six_hinges && j < kDof; ++j) six_hinges = m->jnt_type[j] == mjJNT_HINGE;
  if (!six_hinges) {
    im.reject(std::to_string(m->njnt) + " joints, nq = " + std::to_string(m->nq), kExpectedModel);
  }
  for (int j = 0; j < kDof; ++j) {
    if (!m->jnt_limited[j]) {
      im.reject("joint '" + model_name(m, mjOBJ_JOINT, j) + "' has no range",
                "limited hinge joints");
    }
  }

  for (int j = 0; j < kDof; ++j) {
    for (int b = m->site_bodyid[im.site]; b > 0 && !im.carries_probe[j]; b = m->body_parentid[b])
      im.carries_probe[j] = m->jnt_bodyid[j] == b;
  }

  // Each joint needs one plain motor: force = gain * ctrl, torque = gear * force.
  for (int j = 0; j < kDof; ++j) {
    im.actuator[j] = -1;
    for (int a = 0; a < m->nu; ++a) {
      if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == j)
        im.actuator[j] = a;
    }
    const int a = im.actuator[j];
    const bool motor = a >= 0 && m->actuator_dyntype[a] == mjDYN_NONE &&
                       m->actuator_gaintype[a] == mjGAIN_FIXED &&
                       m->actuator_biastype[a] == mjBIAS_NONE &&
                       m->actuator_gainprm[mjNGAIN * a] * m->actuator_gear[6 * a] != 0;
    if (!motor) {
      im.reject("joint '" + model_name(m, mjOBJ_JOINT, j) + "' has no motor actuator",
                "a <motor> on each of the six joints");
    }
    im.ctrl_per_nm[j] = 1.0 / (m->actuator_gainprm[mjNGAIN * a] * m->actuator_gear[6 * a]);
  }

  const int object_body = mj_name2id(m, mjOBJ_BODY, "object");
  if (object_body < 0) im.reject("no body 'object'", "a body 'object' holding the object mesh");
  if (m->body_weldid[object_body] != 0) {
    im.reject("body 'object' moves", "a body 'object' fixed in the world");
  }

  im.kp = config.joint_kp > 0 ? config.joint_kp : im.custom_numeric("joint_kp", kDefaultKp);
  im.kd = config.joint_kd > 0 ? config.joint_kd : im.custom_numeric("joint_kd", kDefaultKd);
  if (!(im.kp > 0) || !(im.kd > 0)) im.reject("joint_kp or joint_kd <= 0", "positive gains");

  m->opt.timestep = config.physics_dt;
  if (!config.gravity) mju_zero3(m->opt.gravity);
  if (config.discard_visual_geoms) {
    im.dynamics = mujoco_loading::load_with_object(mjcf_path, object, /*discard_visual=*/true);
    if (im.dynamics) {
      im.dynamics->opt.timestep = m->opt.timestep;
      mju_copy3(im.dynamics->opt.gravity, m->opt.gravity);
      if (!mujoco_loading::same_dynamics(m, im.dynamics)) {
        mj_deleteModel(im.dynamics);
        im.dynamics = nullptr;
      }
    }
  }

  im.lower.resize(kDof);
  im.upper.resize(kDof);
  im.home.resize(kDof);
  const int key = mj_name2id(m, mjOBJ_KEY, "home");
  for (int j = 0; j < kDof; ++j) {
    im.lower[j] = m->jnt_range[2 * j];
    im.upper[j] = m->jnt_range[2 * j + 1];
    im.home[j] = key >= 0 ? m->key_qpos[key * m->nq + j] : m->qpos0[j];
  }

  // The object body is welded to the world, so its pose at qpos0 is its pose.
  mjData* d = mj_makeData(m);
  mj_kinematics(m, d);
  im.X_WO.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * object_body);
  im.X_WO.translation() = Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * object_body);
  mj_deleteData(d);
}

ArmModel::~ArmModel() = default;

int ArmModel::dof() const { return kDof; }
const ArmConfig& ArmModel::config() const { return impl_->config; }
Eigen::Isometry3d ArmModel::object_pose_world() const { return impl_->X_WO; }

int ArmModel::object_face_count() const {
  const int mesh = mj_name2id(impl_->model, mjOBJ_MESH, "object");
  return mesh < 0 ? 0 : impl_->model->mesh_facenum[mesh];
}
Eigen::VectorXd ArmModel::home_positions() const { return impl_->home; }
Eigen::VectorXd ArmModel::lower_limits() const { return impl_->lower; }
Eigen::VectorXd ArmModel::upper_limits() const { return impl_->upper; }
const void* ArmModel::mujoco_model() const { return impl_->model; }
const void* ArmModel::mujoco_dynamics_model() const { return impl_->stepped(); }
bool ArmModel::steps_without_visual_geoms() const { return impl_->dynamics != nullptr; }

// ---------------------------------------------------------------------------------------------

// The controller keeps a joint reference q_ref whose forward kinematics follows the reference
// probe pose X_ref, integrated exactly on SE(3): X_ref(t0 + tau) = X_ref(t0) exp([v] tau) for the
// constant command v. The joint path is planned once per segment (at most kMaxSegment long, one
// servo period in practice), not at every physics step: both ends are exact, q1 solving
// FK(q1) = X_ref(t0 + T) by Newton steps and the velocities qdot = J_S^+(q) v there, and the
// path between them is the cubic Hermite interpolant of those ends. Its deviation from the
// resolved-rate path is O(T^4 |q^(4)|) (sub-nanometre over 40 ms at servoing speeds) and does not
// accumulate, since every segment starts on the exact end of the previous one. Planning per
// segment rather than per step is what keeps the controller a small share of the physics.
constexpr double kMaxSegment = 0.04;          // s
constexpr double kSegmentTolerance = 1e-12;   // end-node pose residual (m + rad)
constexpr int kSegmentNewtonIterations = 6;

struct ArmState::Impl {
  const ArmModel::Impl* arm;
  const mjModel* m;
  mjData* sim = nullptr;  // the simulated arm
  mjData* ref = nullptr;  // kinematics of the joint reference (segment ends and limit clips)
  Vector6d command = Vector6d::Zero();
  Eigen::Isometry3d X_ref = Eigen::Isometry3d::Identity();
  Vector6d q_ref = Vector6d::Zero();
  Vector6d qdot_ref = Vector6d::Zero();

  // The planned segment: the Hermite data and how far along it the reference is.
  struct Segment {
    // End positions and velocities, and the reference pose at its end (zero until planned, so
    // that resetting a segment copies no uninitialised numbers).
    Vector6d q0 = Vector6d::Zero(), q1 = Vector6d::Zero(), m0 = Vector6d::Zero(), m1 = Vector6d::Zero();
    Eigen::Isometry3d X1 = Eigen::Isometry3d::Identity();
    double duration = 0;
    long long steps = 0, done = 0;
    bool active() const { return done < steps; }
  } segment;

  explicit Impl(const ArmModel::Impl& model) : arm(&model), m(model.stepped()) {
    sim = mj_makeData(m);
    ref = mj_makeData(m);
  }
  ~Impl() {
    mj_deleteData(sim);
    mj_deleteData(ref);
  }

  // As constructed: both datas as mj_makeData leaves them (it ends with mj_resetData), no command,
  // no segment, the kinematics cache empty.
  void reset() {
    mj_resetData(m, sim);
    mj_resetData(m, ref);
    command.setZero();
    X_ref.setIdentity();
    q_ref.setZero();
    qdot_ref.setZero();
    segment = Segment{};
    kinematics_q.setConstant(std::numeric_limits<double>::quiet_NaN());
    kinematics_J.setZero();
  }

  Eigen::Map<Vector6d> qpos() { return Eigen::Map<Vector6d>(sim->qpos); }
  Eigen::Map<Vector6d> qvel() { return Eigen::Map<Vector6d>(sim->qvel); }

  // Puts the arm at rest at q and the reference on it.
  void rest_at(const Vector6d& q) {
    qpos() = q;
    qvel().setZero();
    mju_zero(sim->qacc_warmstart, m->nv);
    mju_zero(sim->ctrl, m->nu);
    update_kinematics(m, sim);
    set_reference(q);
    qdot_ref.setZero();
  }

  void set_reference(const Vector6d& q) {
    q_ref = q;
    reference_kinematics(q);
    X_ref = site_pose(ref, arm->site);
    segment = Segment{};
  }

  // Forward kinematics of the reference data at q (the frames probe_jacobian reads), and the
  // probe Jacobian there. A segment starts where the previous one ended, so the kinematics of
  // its end are kept and reused rather than recomputed.
  Vector6d kinematics_q = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  Matrix6d kinematics_J = Matrix6d::Zero();
  const Matrix6d& reference_kinematics(const Vector6d& q) {
    if (q == kinematics_q) return kinematics_J;
    Eigen::Map<Vector6d>(ref->qpos) = q;
    update_kinematics(m, ref);
    kinematics_q = q;
    kinematics_J = arm->probe_jacobian(ref);
    return kinematics_J;
  }

  // Plans the reference over the next `steps` physics steps of dt under the current command.
  void plan_segment(long long steps, double dt) {
    const double lambda = arm->config.dls_damping;
    Segment& g = segment;
    g.steps = steps;
    g.done = 0;
    g.duration = steps * dt;
    g.q0 = q_ref;
    g.m0 = damped_solve(reference_kinematics(q_ref), command, lambda);
    g.X1 = X_ref * servo::twist_exp(command, g.duration);
    Vector6d q = q_ref + g.duration * g.m0;  // predictor; Newton corrects it
    for (int it = 0;; ++it) {
      const Matrix6d& J = reference_kinematics(q);
      const Vector6d residual = pose_residual(site_pose(ref, arm->site), g.X1);
      if (residual.norm() < kSegmentTolerance || it == kSegmentNewtonIterations) {
        g.q1 = q;
        g.m1 = damped_solve(J, command, lambda);
        return;
      }
      q += damped_solve(J, residual, lambda);
    }
  }

  // The cubic Hermite interpolant of the segment at fraction s in [0, 1]: position and velocity.
  void hermite(double s, Vector6d& q, Vector6d& qdot) const {
    const Segment& g = segment;
    const double T = g.duration, s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
    const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1;
    const double d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
    q = h00 * g.q0 + h10 * T * g.m0 + h01 * g.q1 + h11 * T * g.m1;
    qdot = d00 / T * g.q0 + d10 * g.m0 + d01 / T * g.q1 + d11 * g.m1;
  }

  // The joint reference over one step, for the joint loop: where it is and how fast it moves at
  // the start of the step, and its acceleration over the step (to the velocity at its end).
  struct Feedforward {
    Vector6d q, qdot, qddot;
  };

  // Advances the reference by one physics step dt; `steps_left` (this one included) bounds the
  // segment planned when none is running.
  Feedforward step_reference(double dt, long long steps_left, ArmFaults& faults) {
    Feedforward ff{q_ref, qdot_ref, Vector6d::Zero()};
    if (command.isZero()) {
      qdot_ref.setZero();
      segment = Segment{};
    } else {
      advance_reference(dt, steps_left, faults);
    }
    ff.qddot = (qdot_ref - ff.qdot) / dt;
    return ff;
  }

  void advance_reference(double dt, long long steps_left, ArmFaults& faults) {
    if (!segment.active()) {
      const long long max_steps = std::max(1LL, std::llround(kMaxSegment / dt));
      plan_segment(std::min(steps_left, max_steps), dt);
    }
    Segment& g = segment;
    ++g.done;
    Vector6d q, qdot;
    if (g.done == g.steps) {
      q = g.q1, qdot = g.m1;
      X_ref = g.X1;
    } else {
      hermite(static_cast<double>(g.done) / g.steps, q, qdot);
    }

    bool clipped = false;
    for (int j = 0; j < kDof; ++j) {
      const bool below = q[j] < arm->lower[j];
      const bool above = q[j] > arm->upper[j];
      if (!below && !above) continue;
      q[j] = below ? arm->lower[j] : arm->upper[j];
      clipped = true;
      std::ostringstream text;
      text << "joint '" << model_name(m, mjOBJ_JOINT, j) << "' reached its "
           << (below ? "lower" : "upper") << " limit " << q[j] << " rad";
      append_detail(faults, text.str());
    }
    q_ref = q;
    qdot_ref = qdot;
    if (clipped) {
      faults.joint_limit = true;
      command.setZero();
      set_reference(q);
      qdot_ref.setZero();
    }
  }

  // Computed torque on the joint reference. MuJoCo's Euler step integrates joint damping B
  // implicitly: (M + dt B) qacc = tau - bias - B qdot. Inverting exactly that,
  //   tau = (M + dt B) (qddot_ref + Kp e + Kd e_dot) + bias + B qdot,
  // with M and the bias forces (gravity, Coriolis) from mj_step1 at the current state. The
  // reference acceleration is fed forward, a new command's velocity step included, so that the
  // step lands on the reference velocity (torque limits permitting) and a command is not
  // followed by the overshoot of a PD loop catching up on its lag.
  void apply_torques(const Feedforward& ff, double dt) {
    const Eigen::Map<const Vector6d> damping(m->dof_damping);
    const Vector6d e = ff.q - qpos();
    const Vector6d e_dot = ff.qdot - qvel();
    const Vector6d qacc = ff.qddot + arm->kp * e + arm->kd * e_dot;
    Vector6d M_qacc;
    mj_mulM(m, sim, M_qacc.data(), qacc.data());  // M qacc on MuJoCo's sparse qM
    const Vector6d tau = M_qacc + dt * damping.cwiseProduct(qacc) +
                         Eigen::Map<const Vector6d>(sim->qfrc_bias) + damping.cwiseProduct(qvel());
    for (int j = 0; j < kDof; ++j) {
      const int a = arm->actuator[j];
      double u = tau[j] * arm->ctrl_per_nm[j];
      if (m->actuator_ctrllimited[a]) {
        u = std::clamp(u, m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]);
      }
      sim->ctrl[a] = u;
    }
  }

  // Reports MuJoCo warnings raised since `before` and a non-finite state in the step that began
  // at `step_time` (MuJoCo resets the data, time included, when it meets a bad number); true
  // when unstable.
  bool check_stability(const std::array<int, mjNWARNING>& before, double step_time,
                       ArmFaults& faults) {
    bool unstable = false;
    for (int w = 0; w < mjNWARNING; ++w) {
      if (sim->warning[w].number == before[w]) continue;
      unstable = true;
      append_detail(faults, std::string("MuJoCo warning: ") + kWarningNames[w] + " (info " +
                                std::to_string(sim->warning[w].lastinfo) + ")");
    }
    if (!qpos().allFinite() || !qvel().allFinite()) {
      unstable = true;
      append_detail(faults, "non-finite joint state");
    }
    if (unstable) {
      if (!last_warning().empty()) append_detail(faults, one_line(last_warning()));
      std::ostringstream text;
      text << "in the step from t = " << step_time << " s";
      append_detail(faults, text.str());
    }
    return unstable;
  }
};

ArmState::ArmState(const ArmModel& model) : impl_(std::make_unique<Impl>(*model.impl_)) {
  impl_->rest_at(model.impl_->home);
}

void ArmState::reset() {
  impl_->reset();
  impl_->rest_at(impl_->arm->home);
}

ArmState::~ArmState() = default;
ArmState::ArmState(ArmState&&) noexcept = default;

double ArmState::teleport_to(const Eigen::Isometry3d& X_WS) {
  Impl& s = *impl_;
  const ArmModel::Impl& arm = *s.arm;
  Vector6d q = s.qpos();
  double error = 0;
  for (int it = 0;; ++it) {
    s.qpos() = q;
    update_kinematics(s.m, s.sim);
    const Eigen::Isometry3d X = site_pose(s.sim, arm.site);
    error = pose_error_norm(X, X_WS);
    if (error < kTeleportTolerance || it == kTeleportIterations) break;
    Vector6d dq = damped_solve(arm.probe_jacobian(s.sim), pose_residual(X, X_WS), arm.config.dls_damping);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > kTeleportMaxStep) dq *= kTeleportMaxStep / largest;
    q = (q + dq).cwiseMax(arm.lower).cwiseMin(arm.upper);
  }
  s.rest_at(q);
  return error;
}

void ArmState::set_joint_positions(const Eigen::VectorXd& q) {
  if (q.size() != kDof) {
    throw std::invalid_argument("set_joint_positions: expected 6 joint positions, got " +
                                std::to_string(q.size()));
  }
  if (!q.allFinite()) throw std::invalid_argument("set_joint_positions: q is not finite");
  impl_->rest_at(q);
}

void ArmState::command_twist(const servo::Vector6d& v_S) {
  if (!v_S.allFinite()) throw std::invalid_argument("command_twist: the twist is not finite");
  impl_->command = v_S;
}

ArmFaults ArmState::advance(double duration) {
  Impl& s = *impl_;
  const mjModel* m = s.m;
  const double dt = m->opt.timestep;
  const long long steps = std::llround(duration / dt);
  if (!(duration >= 0) || std::abs(steps * dt - duration) > 1e-9 * std::max(1.0, duration)) {
    throw std::invalid_argument("advance(" + std::to_string(duration) +
                                "): expected a whole number of physics steps of " +
                                std::to_string(dt) + " s");
  }
  ArmFaults faults;
  last_warning().clear();
  try {
    // A new advance starts a new segment: the command may have changed since the last one.
    s.segment = Impl::Segment{};
    for (long long k = 0; k < steps; ++k) {
      const double step_time = s.sim->time;
      std::array<int, mjNWARNING> warnings;
      for (int w = 0; w < mjNWARNING; ++w) warnings[w] = s.sim->warning[w].number;
      if (s.arm->config.kinematic) {
        s.step_reference(dt, steps - k, faults);
        s.qpos() = s.q_ref;
        s.qvel() = s.qdot_ref;
        s.sim->time += dt;
      } else {
        // mj_step split in two so that the torques use M and the bias forces of this state
        // (mj_step2 integrates with Euler, which apply_torques inverts).
        mj_step1(m, s.sim);
        s.apply_torques(s.step_reference(dt, steps - k, faults), dt);
        mj_step2(m, s.sim);
      }
      if (s.check_stability(warnings, step_time, faults)) {
        faults.unstable = true;
        break;
      }
    }
  } catch (const std::runtime_error& e) {
    faults.unstable = true;
    append_detail(faults, one_line(e.what()));
  }
  if (faults.any()) s.command.setZero();
  update_kinematics(m, s.sim);
  return faults;
}

double ArmState::time() const { return impl_->sim->time; }

Eigen::VectorXd ArmState::joint_positions() const { return impl_->qpos(); }

Eigen::VectorXd ArmState::joint_velocities() const { return impl_->qvel(); }

Eigen::Isometry3d ArmState::probe_pose_world() const {
  return site_pose(impl_->sim, impl_->arm->site);
}

servo::Vector6d ArmState::achieved_twist() const {
  const Impl& s = *impl_;
  return s.arm->probe_jacobian(s.sim) * Eigen::Map<const Vector6d>(s.sim->qvel);
}

}  // namespace usvs::sim
