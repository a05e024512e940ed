<!--
  usvs scene: a 6-DOF UR-style arm on a table holding a 2-D ultrasound probe over a water tank.

  Kinematics (zero configuration = arm straight up; every body frame is parallel to the world):
    j1 shoulder_pan  axis z, 0.10 m above the table top
    j2 shoulder_lift axis y, +0.09 m up, 0.135 m lateral (+y)
    j3 elbow         axis y, upper arm 0.40 m, -0.12 m lateral
    j4 wrist_1       axis y, forearm 0.37 m
    j5 wrist_2       axis z, +0.095 m lateral
    j6 wrist_3       axis y, +0.095 m along the arm; the flange is 0.08 m further along +y
  Reach: 0.87 m from shoulder to wrist_3 with the arm stretched, plus the 0.21 m tool.
  Link masses: shoulder 3.7 kg, upper arm 6.0, forearm 2.5, wrist_1 1.2, wrist_2 1.2, wrist_3
  0.25; armature 0.1 / 0.02 kg m^2 and damping 2 / 0.5 N m s/rad (j1-j3 / j4-j6); motor torque
  limits 150 / 28 N m.
  The probe housing (0.2 kg) extends 0.13 m from the flange along wrist_3 +y, the tool axis.
  Site "probe" sits on the transducer face: its y is the tool axis (depth into the tissue), z is
  normal to the image plane and x runs along the transducer array.

  The mesh "object" is supplied at run time (usvs writes it into MuJoCo's virtual file system as
  object.stl); body "object" places it in the world: X_WO. At the keyframe "home" the probe face
  is 6 cm above the object centre, y pointing down and z along world +x:
  q = (0, 0.25, 1.9, pi/2 - 2.15, -pi/2, 0), the elbow bent 109 degrees, the wrist far from its
  singularity (wrist_2 = 0) and every joint at least 0.89 rad from its limits.

  The controller (sim/arm/arm.cc) computes joint torques; the motors only apply them.
  custom numeric joint_kp / joint_kd: the default gains of its computed-torque joint loop
  (1/s^2 and 1/s: natural frequency 60 rad/s, critically damped).
-->
<mujoco model="usvs_arm">
  <compiler angle="radian"/>

  <!-- MuJoCo 2.2 sizes each mjData from the model: by default a 1.28 M-number stack (10 MB) and
       room for 500 constraint rows and 100 contacts, allocated and cleared once per episode. Six
       limited joints and no contacts need at most 12 rows and a few thousand numbers of stack;
       these sizes leave ample margin (an overflow is a MuJoCo warning or error, recorded as an
       'unstable' fault, never a silent number). -->
  <size nstack="50000" njmax="60" nconmax="5"/>

  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler">
    <flag contact="disable"/>
  </option>

  <custom>
    <numeric name="joint_kp" data="3600"/>
    <numeric name="joint_kd" data="120"/>
  </custom>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <mesh name="object" file="object.stl"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45"
             width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <material name="table" rgba="0.62 0.5 0.38 1"/>
    <material name="metal" rgba="0.72 0.74 0.78 1"/>
    <material name="joint" rgba="0.2 0.3 0.5 1"/>
    <material name="probe" rgba="0.92 0.92 0.88 1"/>
    <material name="transducer" rgba="0.15 0.15 0.15 1"/>
    <material name="glass" rgba="0.75 0.9 1 0.18"/>
    <material name="water" rgba="0.35 0.6 0.9 0.22"/>
    <material name="object" rgba="0.85 0.35 0.3 1"/>
  </asset>

  <default>
    <!-- Nothing collides: the probe slices the object, it never touches it. -->
    <geom contype="0" conaffinity="0" material="metal"/>
    <joint type="hinge" limited="true"/>
    <motor ctrllimited="true"/>
    <default class="large">
      <joint armature="0.1" damping="2"/>
      <motor ctrlrange="-150 150"/>
    </default>
    <default class="small">
      <joint armature="0.02" damping="0.5"/>
      <motor ctrlrange="-28 28"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.4 -1.2 2.0" dir="0 0.5 -1" diffuse="0.8 0.8 0.8"/>
    <light name="fill" pos="-1 1 1.8" dir="0.5 -0.3 -1" diffuse="0.3 0.3 0.3"/>
    <camera name="overview" pos="1.55 -1.25 0.85" xyaxes="0.72 0.69 0 -0.2 0.21 0.95"/>

    <geom name="floor" type="plane" pos="0 0 -0.75" size="2 2 0.05" material="floor"/>

    <!-- Table: top surface at z = 0. -->
    <geom name="table_top" type="box" pos="0.3 0.05 -0.02" size="0.6 0.45 0.02" material="table"/>
    <geom name="table_leg1" type="box" pos="-0.25 -0.35 -0.385" size="0.025 0.025 0.345" material="table"/>
    <geom name="table_leg2" type="box" pos="-0.25 0.45 -0.385" size="0.025 0.025 0.345" material="table"/>
    <geom name="table_leg3" type="box" pos="0.85 -0.35 -0.385" size="0.025 0.025 0.345" material="table"/>
    <geom name="table_leg4" type="box" pos="0.85 0.45 -0.385" size="0.025 0.025 0.345" material="table"/>

    <!-- Water tank (visual only): 0.30 x 0.30 x 0.22 m glass box, water up to 0.19 m. -->
    <body name="tank" pos="0.5 0.11 0">
      <inertial pos="0 0 0.1" mass="20" diaginertia="0.3 0.3 0.3"/>
      <geom name="tank_bottom" type="box" pos="0 0 0.003" size="0.15 0.15 0.003" material="glass"/>
      <geom name="tank_wall_xn" type="box" pos="-0.147 0 0.11" size="0.003 0.15 0.11" material="glass"/>
      <geom name="tank_wall_xp" type="box" pos="0.147 0 0.11" size="0.003 0.15 0.11" material="glass"/>
      <geom name="tank_wall_yn" type="box" pos="0 -0.147 0.11" size="0.144 0.003 0.11" material="glass"/>
      <geom name="tank_wall_yp" type="box" pos="0 0.147 0.11" size="0.144 0.003 0.11" material="glass"/>
      <geom name="water" type="box" pos="0 0 0.098" size="0.144 0.144 0.092" material="water"/>
    </body>

    <!-- The imaged object, fixed in the world; its frame is the mesh frame {O}, 6 cm below the
         probe face at "home". Its inertia is given so that MuJoCo never needs the mesh volume
         (a static body's mass plays no part, and a thin or open mesh would be refused). -->
    <body name="object" pos="0.50361413629725349 0.11 0.10504263245655776">
      <inertial pos="0 0 0" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
      <geom name="object" type="mesh" mesh="object" material="object"/>
    </body>

    <!-- Arm base, bolted to the table. -->
    <body name="base" pos="0 0 0">
      <inertial pos="0 0 0.05" mass="4" diaginertia="0.0072 0.0072 0.0098"/>
      <geom name="base" type="cylinder" pos="0 0 0.045" size="0.07 0.045" material="joint"/>

      <body name="shoulder" pos="0 0 0.10">
        <inertial pos="0 0 0.045" mass="3.7" diaginertia="0.0103 0.0103 0.0067"/>
        <joint name="shoulder_pan" class="large" axis="0 0 1" range="-2.967 2.967"/>
        <geom name="shoulder" type="cylinder" pos="0 0 0.045" size="0.06 0.05"/>
        <geom name="shoulder_housing" type="cylinder" pos="0 0.07 0.09" quat="0.7071068 0.7071068 0 0"
              size="0.06 0.07" material="joint"/>

        <body name="upper_arm" pos="0 0.135 0.09">
          <inertial pos="0 0 0.2" mass="6" diaginertia="0.0854 0.0854 0.0108"/>
          <joint name="shoulder_lift" class="large" axis="0 1 0" range="-2.094 2.094"/>
          <geom name="upper_arm" type="capsule" fromto="0 0 0.06 0 0 0.34" size="0.05"/>
          <geom name="elbow_housing" type="cylinder" pos="0 -0.06 0.4" quat="0.7071068 0.7071068 0 0"
                size="0.055 0.065" material="joint"/>

          <body name="forearm" pos="0 -0.12 0.40">
            <inertial pos="0 0 0.185" mass="2.5" diaginertia="0.0301 0.0301 0.0031"/>
            <joint name="elbow" class="large" axis="0 1 0" range="-2.793 2.793"/>
            <geom name="forearm" type="capsule" fromto="0 0 0.05 0 0 0.33" size="0.04"/>
            <geom name="wrist_1_housing" type="cylinder" pos="0 0.045 0.37" quat="0.7071068 0.7071068 0 0"
                  size="0.045 0.05" material="joint"/>

            <body name="wrist_1" pos="0 0 0.37">
              <inertial pos="0 0.05 0" mass="1.2" diaginertia="0.0016 0.0012 0.0016"/>
              <joint name="wrist_1" class="small" axis="0 1 0" range="-3.1416 3.1416"/>
              <geom name="wrist_1" type="cylinder" pos="0 0.095 0.0" size="0.045 0.05" material="joint"/>

              <body name="wrist_2" pos="0 0.095 0">
                <inertial pos="0 0 0.05" mass="1.2" diaginertia="0.0016 0.0016 0.0012"/>
                <joint name="wrist_2" class="small" axis="0 0 1" range="-3.1416 3.1416"/>
                <geom name="wrist_2" type="cylinder" pos="0 0.04 0.095" quat="0.7071068 0.7071068 0 0"
                      size="0.045 0.045" material="joint"/>

                <body name="wrist_3" pos="0 0 0.095">
                  <inertial pos="0 0.06 0" mass="0.25" diaginertia="0.00015 0.0002 0.00015"/>
                  <joint name="wrist_3" class="small" axis="0 1 0" range="-4.7124 4.7124"/>
                  <geom name="flange" type="cylinder" pos="0 0.07 0" quat="0.7071068 0.7071068 0 0"
                        size="0.04 0.01"/>

                  <!-- Probe housing on the flange: handle, head, transducer face. -->
                  <body name="probe_housing" pos="0 0.08 0">
                    <inertial pos="0 0.065 0" mass="0.2" diaginertia="0.00029 0.000044 0.00032"/>
                    <geom name="probe_mount" type="cylinder" pos="0 0.01 0" quat="0.7071068 0.7071068 0 0"
                          size="0.025 0.01" material="probe"/>
                    <geom name="probe_handle" type="capsule" fromto="0 0.02 0 0 0.095 0" size="0.017"
                          material="probe"/>
                    <geom name="probe_head" type="box" pos="0 0.11 0" size="0.024 0.017 0.009"
                          material="probe"/>
                    <geom name="probe_face" type="box" pos="0 0.1285 0" size="0.021 0.0015 0.006"
                          material="transducer"/>
                    <site name="probe" pos="0 0.13 0" size="0.004" rgba="1 0.8 0 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="shoulder_pan" class="large" joint="shoulder_pan"/>
    <motor name="shoulder_lift" class="large" joint="shoulder_lift"/>
    <motor name="elbow" class="large" joint="elbow"/>
    <motor name="wrist_1" class="small" joint="wrist_1"/>
    <motor name="wrist_2" class="small" joint="wrist_2"/>
    <motor name="wrist_3" class="small" joint="wrist_3"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.25 1.9 -0.57920367320510344 -1.5707963267948966 0"/>
  </keyframe>
</mujoco>
