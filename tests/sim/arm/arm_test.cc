#include "sim/arm/arm.h"

#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <Eigen/SVD>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "sim/core/input_error.h"
#include "sim/mesh/mesh_shapes.h"

namespace usvs::sim {
namespace {

using servo::Vector6d;

const std::string kScene = USVS_SOURCE_DIR "/scenes/arm.xml";

// A regular octahedron of circumradius r about the origin, faces counter-clockwise from outside.
TriangleMesh octahedron(double r) {
  TriangleMesh mesh;
  mesh.vertices = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  mesh.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return mesh;
}

ArmConfig kinematic_config() {
  ArmConfig config;
  config.kinematic = true;
  return config;
}

Vector6d test_twist() {
  Vector6d v;
  v << 0.01, -0.006, 0.008, 0.05, -0.04, 0.1;  // m/s, rad/s
  return v;
}

double position_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return servo::pose_error(a, b).position_norm();
}

double rotation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return servo::pose_error(a, b).rotation_norm();
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

// The smallest MJCF ArmModel accepts: six hinges in a chain of capsules, the site "probe" at its
// tip, a motor on each joint and the object body; written to a temporary file. `geom` and `motor`
// are extra attributes of every capsule (and the object's geom) and every motor, `option` the
// content of <option>.
std::string capsule_chain_mjcf(const std::string& file, const std::string& geom,
                               const std::string& motor, const std::string& option) {
  std::string chain, motors;
  const char* axes[] = {"0 0 1", "0 1 0", "0 1 0", "0 1 0", "0 0 1", "0 1 0"};
  for (int j = 0; j < 6; ++j) {
    const std::string name = "j" + std::to_string(j);
    chain += "<body pos='0 0.05 0.1'><joint name='" + name + "' axis='" + axes[j] +
             "' range='-3 3' limited='true'/>"
             "<geom type='capsule' size='0.02' fromto='0 0 0 0 0 0.1' " + geom + "/>";
    motors += "<motor joint='" + name + "' " + motor + "/>";
  }
  chain += "<site name='probe' pos='0 0 0.1'/>";
  for (int j = 0; j < 6; ++j) chain += "</body>";
  return write_temp(file, R"(
<mujoco>
  <compiler angle="radian"/>
  <option>)" + option + R"(</option>
  <asset><mesh name="object" file="object.stl"/></asset>
  <worldbody>
    <body name="object" pos="0.3 0 0"><geom type="mesh" mesh="object" )" + geom + R"(/></body>
    <body euler="0.3 0.2 0">)" + chain + R"(</body>
  </worldbody>
  <actuator>)" + motors + R"(</actuator>
</mujoco>)");
}

TEST(ArmModelTest, LoadsSceneWithSixJointsAndObject) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  EXPECT_EQ(model.dof(), 6);
  EXPECT_NE(model.mujoco_model(), nullptr);
  ASSERT_EQ(model.home_positions().size(), 6);
  const Eigen::VectorXd margin_low = model.home_positions() - model.lower_limits();
  const Eigen::VectorXd margin_high = model.upper_limits() - model.home_positions();
  // Far from every limit: at least 0.8 rad on each side.
  EXPECT_GT(margin_low.minCoeff(), 0.8);
  EXPECT_GT(margin_high.minCoeff(), 0.8);
  EXPECT_TRUE(model.object_pose_world().linear().isIdentity(1e-12));
  EXPECT_NEAR(model.object_pose_world().translation().z(), 0.10504263245655776, 1e-12);
  EXPECT_EQ(model.object_face_count(), 8);  // the octahedron, as given
}

TEST(ArmModelTest, RefusesAnObjectBeyondMujocosStlLimitNamingTheCount) {
  // The scene never hands the arm such a mesh (it passes the simplified copy); a direct caller
  // gets the limit spelled out, not MuJoCo's message about a file that is not on disk.
  const TriangleMesh big = make_ellipsoid_with_faces(0.01, 0.025, 0.04, 210000);
  try {
    const ArmModel model(kScene, big, ArmConfig{});
    FAIL() << "accepted " << big.faces.size() << " faces";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), kScene + ": object mesh = " + std::to_string(big.faces.size()) +
                                         " faces: expected 1 to 200000 faces (MuJoCo 2.2's STL limit)");
  }
}

TEST(ArmStateTest, HomeProbePointsDownSixCentimetresAboveObject) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  const ArmState state(model);
  const Eigen::Isometry3d X_WS = state.probe_pose_world();
  EXPECT_TRUE(X_WS.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1), 1e-6))
      << X_WS.linear().col(1).transpose();
  EXPECT_NEAR(X_WS.linear().col(2).z(), 0.0, 1e-6);
  const Eigen::Isometry3d X_OS = model.object_pose_world().inverse() * X_WS;
  EXPECT_TRUE(X_OS.translation().isApprox(Eigen::Vector3d(0, 0, 0.06), 1e-9))
      << X_OS.translation().transpose();
}

TEST(ArmStateTest, HomeIsWellConditioned) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  const Eigen::VectorXd q0 = model.home_positions();
  const Eigen::Isometry3d X0 = state.probe_pose_world();
  // Central-difference body Jacobian of the probe at home (measured sigma_min 0.23).
  Eigen::Matrix<double, 6, 6> J;
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Eigen::VectorXd q = q0;
    q[j] += h;
    state.set_joint_positions(q);
    const Vector6d plus = servo::twist_log(X0.inverse() * state.probe_pose_world());
    q[j] -= 2 * h;
    state.set_joint_positions(q);
    const Vector6d minus = servo::twist_log(X0.inverse() * state.probe_pose_world());
    J.col(j) = (plus - minus) / (2 * h);
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(J);
  EXPECT_GT(svd.singularValues().minCoeff(), 0.2) << svd.singularValues().transpose();
}

TEST(ArmStateTest, TeleportReachesNearbyPose) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  offset.translation() = Eigen::Vector3d(0.012, -0.01, 0.0125);  // 2 cm
  offset.linear() =
      Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, -1).normalized()).matrix();
  const Eigen::Isometry3d target = state.probe_pose_world() * offset;
  const double error = state.teleport_to(target);
  EXPECT_LT(error, 1e-9);
  EXPECT_LT(position_error(state.probe_pose_world(), target), 1e-9);
  EXPECT_LT(rotation_error(state.probe_pose_world(), target), 1e-9);
  EXPECT_TRUE(state.joint_velocities().isZero(0));
  EXPECT_TRUE(state.achieved_twist().isZero(0));
}

TEST(ArmStateTest, KinematicTwistMovesAsExponential) {
  const ArmModel model(kScene, octahedron(0.03), kinematic_config());
  ArmState state(model);
  const Eigen::Isometry3d X0 = state.probe_pose_world();
  const Vector6d v = test_twist();
  state.command_twist(v);
  for (int i = 0; i < 25; ++i) ASSERT_FALSE(state.advance(0.02).any());
  EXPECT_NEAR(state.time(), 0.5, 1e-12);
  const Eigen::Isometry3d expected = X0 * servo::twist_exp(v, 0.5);
  // The reference is integrated exactly on SE(3) and every segment ends on a Newton-solved
  // joint configuration, so 25 chained segments end where the exponential does, to the Newton
  // tolerance (1e-12), not to an accumulated integration error.
  EXPECT_LT(position_error(state.probe_pose_world(), expected), 1e-10);
  EXPECT_LT(rotation_error(state.probe_pose_world(), expected), 1e-10);
  // The joint velocities are J^+ v with damping 1e-3 at the final configuration.
  EXPECT_LT((state.achieved_twist() - v).norm(), 1e-5 * v.norm());
}

TEST(ArmStateTest, DynamicTwistTracksCommand) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  const Eigen::Isometry3d X0 = state.probe_pose_world();
  const Vector6d v = test_twist();
  state.command_twist(v);
  ASSERT_FALSE(state.advance(0.3).any());
  EXPECT_LT((state.achieved_twist() - v).norm(), 0.02 * v.norm());
  for (int i = 0; i < 5; ++i) ASSERT_FALSE(state.advance(0.04).any());
  // Steady state: the semi-implicit Euler velocity is that of the step just taken, half a step
  // behind the reference (measured 1.6e-4 relative).
  EXPECT_LT((state.achieved_twist() - v).norm(), 1e-3 * v.norm())
      << state.achieved_twist().transpose();
  // The command's velocity step is fed forward, so the probe barely lags (measured 1e-7 m).
  const Eigen::Isometry3d expected = X0 * servo::twist_exp(v, 0.5);
  EXPECT_LT(position_error(state.probe_pose_world(), expected), 1e-6);
  EXPECT_LT(rotation_error(state.probe_pose_world(), expected), 1e-5);
}

// reset() returns the state to what the constructor leaves, bit for bit: the same motion follows.
TEST(ArmStateTest, ResetIsAFreshStateWithoutAllocating) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  auto drive = [](ArmState& state) {
    state.command_twist(test_twist());
    EXPECT_FALSE(state.advance(0.2).any());
    return std::make_pair(state.joint_positions(), state.time());
  };
  ArmState fresh(model);
  const auto expected = drive(fresh);
  ArmState reused(model);
  reused.teleport_to(reused.probe_pose_world() * servo::twist_exp(test_twist(), 0.3));
  drive(reused);  // somewhere else, later, with a command and a segment under way
  reused.reset();
  EXPECT_EQ(reused.time(), 0);
  EXPECT_EQ(reused.joint_positions(), ArmState(model).joint_positions());
  const auto again = drive(reused);
  EXPECT_EQ(again.first, expected.first);
  EXPECT_EQ(again.second, expected.second);
}

// The scene's geoms are all visual (contype = conaffinity = 0, explicit inertias): the arm is
// stepped on a twin without them, which must move exactly as the full model, bit for bit.
TEST(ArmModelTest, StepsWithoutVisualGeomsAndMovesIdentically) {
  ArmConfig full_config;
  full_config.discard_visual_geoms = false;
  const ArmModel lean(kScene, octahedron(0.03), ArmConfig{});
  const ArmModel full(kScene, octahedron(0.03), full_config);
  ASSERT_TRUE(lean.steps_without_visual_geoms());
  EXPECT_FALSE(full.steps_without_visual_geoms());
  EXPECT_EQ(static_cast<const mjModel*>(lean.mujoco_dynamics_model())->ngeom, 0);
  EXPECT_GT(static_cast<const mjModel*>(lean.mujoco_model())->ngeom, 20);  // what is rendered
  EXPECT_EQ(full.mujoco_dynamics_model(), full.mujoco_model());

  ArmState a(lean), b(full);
  Vector6d v = test_twist();
  for (int segment = 0; segment < 12; ++segment) {
    v = -0.8 * v.reverse();  // a new command every 40 ms, with gravity on
    a.command_twist(v);
    b.command_twist(v);
    ASSERT_FALSE(a.advance(0.04).any());
    ASSERT_FALSE(b.advance(0.04).any());
    ASSERT_EQ(a.joint_positions(), b.joint_positions()) << "segment " << segment;
    ASSERT_EQ(a.joint_velocities(), b.joint_velocities()) << "segment " << segment;
  }
  EXPECT_TRUE(a.probe_pose_world().isApprox(b.probe_pose_world(), 0));
  EXPECT_EQ(a.achieved_twist(), b.achieved_twist());
  EXPECT_GT((a.joint_positions() - lean.home_positions()).norm(), 1e-3);  // the arm did move
}

// The probe Jacobian is built from the hinge axes and anchors; it must agree with MuJoCo's own
// mj_jacSite (com-based), here through the achieved twist J qdot of a moving arm.
TEST(ArmStateTest, AchievedTwistAgreesWithMujocosSiteJacobian) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  state.command_twist(test_twist());
  ASSERT_FALSE(state.advance(0.12).any());
  const auto* m = static_cast<const mjModel*>(model.mujoco_dynamics_model());
  mjData* d = mj_makeData(m);
  const Eigen::VectorXd q = state.joint_positions(), qdot = state.joint_velocities();
  for (int j = 0; j < 6; ++j) d->qpos[j] = q[j];
  mj_kinematics(m, d);
  mj_comPos(m, d);
  const int site = mj_name2id(m, mjOBJ_SITE, "probe");
  Eigen::Matrix<double, 3, 6, Eigen::RowMajor> jacp, jacr;
  mj_jacSite(m, d, jacp.data(), jacr.data(), site);
  const Eigen::Matrix3d R_WS = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
  Vector6d expected;
  expected << R_WS.transpose() * (jacp * qdot), R_WS.transpose() * (jacr * qdot);
  mj_deleteData(d);
  ASSERT_GT(expected.norm(), 0.01);
  EXPECT_LT((state.achieved_twist() - expected).norm(), 1e-12 * expected.norm())
      << state.achieved_twist().transpose() << "\n" << expected.transpose();
}

// Geoms that carry the bodies' mass (no <inertial>) cannot be discarded: the full model is
// stepped.
TEST(ArmModelTest, KeepsGeomsThatCarryTheInertia) {
  const std::string path = capsule_chain_mjcf("usvs_arm_geom_inertia.xml", "contype='0' conaffinity='0'",
                                              "ctrlrange='-50 50' ctrllimited='true'", "");
  const ArmModel model(path, octahedron(0.03), ArmConfig{});
  EXPECT_FALSE(model.steps_without_visual_geoms());
  EXPECT_EQ(model.mujoco_dynamics_model(), model.mujoco_model());
  ArmState state(model);  // and it still runs
  state.command_twist(0.1 * test_twist());
  EXPECT_FALSE(state.advance(0.04).unstable);
}

TEST(ArmStateTest, DivergingSimulationRaisesUnstableFault) {
  // Unlimited motors and a derivative gain far beyond what the 2 ms step can integrate
  // (Kd dt = 20): the joint loop diverges.
  const std::string path =
      capsule_chain_mjcf("usvs_arm_unstable.xml", "", "", "<flag contact='disable'/>");
  ArmConfig config;
  config.joint_kp = 100;
  config.joint_kd = 1e4;
  const ArmModel model(path, octahedron(0.03), config);
  ArmState state(model);
  state.command_twist(test_twist());
  const ArmFaults faults = state.advance(1.0);
  EXPECT_TRUE(faults.unstable);
  EXPECT_FALSE(faults.joint_limit) << faults.detail;
  EXPECT_NE(faults.detail.find("MuJoCo warning"), std::string::npos) << faults.detail;
}

TEST(ArmModelTest, EmptyObjectMeshThrowsInputError) {
  EXPECT_THROW(ArmModel(kScene, TriangleMesh{}, ArmConfig{}), InputError);
}

TEST(ArmStateTest, NonFiniteCommandIsRejected) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  Vector6d v = Vector6d::Zero();
  v[2] = std::nan("");
  EXPECT_THROW(state.command_twist(v), std::invalid_argument);
}

TEST(ArmStateTest, JointLimitRaisesFaultAndStops) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  // A spin about the probe's y axis turns wrist_3 alone, into its +270 degree limit at ~1.6 s.
  Vector6d v = Vector6d::Zero();
  v[4] = 3.0;
  state.command_twist(v);
  ArmFaults faults;
  for (int i = 0; i < 50 && !faults.any(); ++i) faults = state.advance(0.04);
  ASSERT_TRUE(faults.joint_limit);
  EXPECT_FALSE(faults.unstable);
  EXPECT_NE(faults.detail.find("wrist_3"), std::string::npos) << faults.detail;
  // The command was dropped: the arm comes to rest at the limit.
  EXPECT_FALSE(state.advance(0.5).any());
  EXPECT_NEAR(state.joint_positions()[5], model.upper_limits()[5], 1e-3);
  EXPECT_LT(state.joint_velocities().norm(), 1e-3);
}

TEST(ArmStateTest, GravityWithZeroCommandHoldsStill) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState state(model);
  const Eigen::Isometry3d X0 = state.probe_pose_world();
  ASSERT_FALSE(state.advance(1.0).any());
  EXPECT_LT(position_error(state.probe_pose_world(), X0), 1e-4);
  EXPECT_LT(rotation_error(state.probe_pose_world(), X0), 1e-3);
}

TEST(ArmModelTest, MissingFileThrowsInputErrorNamingIt) {
  const std::string path = "/nonexistent/usvs/arm.xml";
  try {
    const ArmModel model(path, octahedron(0.03), ArmConfig{});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(ArmModelTest, MalformedXmlThrowsInputErrorNamingIt) {
  const std::string path =
      write_temp("usvs_arm_malformed.xml", "<mujoco><worldbody><body></mujoco>");
  try {
    const ArmModel model(path, octahedron(0.03), ArmConfig{});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST(ArmModelTest, ModelWithoutProbeSiteThrowsInputError) {
  const std::string path = write_temp("usvs_arm_no_probe.xml", R"(
<mujoco>
  <worldbody>
    <body name="link"><joint type="hinge" range="-1 1" limited="true"/>
      <geom type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>)");
  try {
    const ArmModel model(path, octahedron(0.03), ArmConfig{});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("probe"), std::string::npos) << e.what();
  }
}

TEST(ArmStateTest, TwoStatesOnTwoThreadsAreBitIdentical) {
  const ArmModel model(kScene, octahedron(0.03), ArmConfig{});
  ArmState a(model), b(model);
  const auto run = [&](ArmState& state) {
    state.command_twist(test_twist());
    for (int i = 0; i < 10; ++i) state.advance(0.04);
    Vector6d w = test_twist();
    w[5] = -0.2;
    state.command_twist(w);
    for (int i = 0; i < 5; ++i) state.advance(0.04);
  };
  std::thread other([&] { run(b); });
  run(a);
  other.join();
  EXPECT_EQ(a.time(), b.time());
  for (int j = 0; j < 6; ++j) {
    EXPECT_EQ(a.joint_positions()[j], b.joint_positions()[j]) << j;
    EXPECT_EQ(a.joint_velocities()[j], b.joint_velocities()[j]) << j;
  }
}

}  // namespace
}  // namespace usvs::sim
