<!--
  UR5e arm with a parallel two-finger gripper, authored in this repository from Universal Robots'
  published DH table (standard DH, metres / radians):

      joint   d [m]    a [m]     alpha [rad]
      1       0.1625   0         pi/2
      2       0       -0.425     0
      3       0       -0.3922    0
      4       0.1333   0         pi/2
      5       0.0997   0        -pi/2
      6       0.0996   0         0

  Each body's frame is DH frame i-1 turned by joint i about its local z, so body i+1 sits at
  pos="a_i 0 d_i", quat=Rx(alpha_i) in body i: qpos = 0 is the DH zero configuration and the
  site "flange" is DH frame 6 (UR's tool0). Geometry is capsules and cylinders along the DH
  links (no vendor meshes); masses are UR's published link masses, inertias rough cylinders.

  This file is the arm alone: robot_sim.kinematics hands it to Pinocchio
  (pin.buildModelFromMJCF) and scene.xml includes it for MuJoCo, so both read the same numbers.
  MuJoCo-only attributes (gravcomp, contype, actuators) are ignored by Pinocchio.

  Collision bits: arm geoms contype=4 conaffinity=3, i.e. they touch the table/floor (bit 0) and
  parts (bit 1) but not each other.
-->
<mujoco model="ur5e">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast" timestep="0.001" cone="elliptic" impratio="10" noslip_iterations="2"/>

  <default>
    <default class="ur5e">
      <joint type="hinge" axis="0 0 1" armature="0.1" damping="1" frictionloss="0"/>
      <geom contype="4" conaffinity="3" condim="3" friction="1 0.005 0.0001" group="2" material="ur_grey"/>
      <site group="4" size="0.005"/>
      <default class="ur5e_wrist">
        <joint armature="0.05" damping="0.5"/>
      </default>
      <default class="ur5e_cap">
        <geom material="ur_blue"/>
      </default>
      <default class="finger">
        <joint type="slide" armature="0.01" damping="5"/>
        <geom material="finger_dark" friction="1.5 0.005 0.0001"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="ur_grey" rgba="0.78 0.79 0.80 1" specular="0.3" shininess="0.5"/>
    <material name="ur_blue" rgba="0.36 0.62 0.80 1" specular="0.3" shininess="0.5"/>
    <material name="ur_black" rgba="0.15 0.15 0.16 1"/>
    <material name="finger_dark" rgba="0.22 0.22 0.24 1"/>
    <material name="pad" rgba="0.55 0.30 0.20 1"/>
  </asset>

  <worldbody>
    <!-- Base mounted on the table surface (z = 0) at the world origin. The arm works in +x, so
         shoulder_link is turned half a turn about z relative to UR's zero pose (which stretches
         along -x). The turn is on shoulder_link, not on base: Pinocchio's MJCF parser drops the
         placement (pos and quat) of a joint-less root body, MuJoCo does not, so the base body
         must stay at the identity for the two to agree. -->
    <body name="base" pos="0 0 0" childclass="ur5e">
      <inertial pos="0 0 0.045" mass="4.0" diaginertia="0.0061 0.0061 0.0113"/>
      <geom name="base_geom" type="cylinder" fromto="0 0 0.002 0 0 0.086" size="0.075" material="ur_black"/>

      <body name="shoulder_link" pos="0 0 0" quat="0 0 0 1" gravcomp="1">
        <inertial pos="0 0 0.12" mass="3.761" diaginertia="0.0102 0.0102 0.0067"/>
        <joint name="shoulder_pan_joint" range="-6.283185307179586 6.283185307179586"/>
        <geom name="shoulder_geom" type="cylinder" fromto="0 0 0.088 0 0 0.20" size="0.06"/>

        <body name="upper_arm_link" pos="0 0 0.1625" quat="0.7071067811865476 0.7071067811865476 0 0" gravcomp="1">
          <inertial pos="-0.2125 0 0" mass="8.058" diaginertia="0.0151 0.1337 0.1337"/>
          <joint name="shoulder_lift_joint" range="-6.283185307179586 6.283185307179586"/>
          <geom name="shoulder_cap" class="ur5e_cap" type="cylinder" fromto="0 0 -0.07 0 0 0.07" size="0.062"/>
          <geom name="upper_arm_geom" type="capsule" fromto="-0.06 0 0 -0.365 0 0" size="0.047"/>

          <body name="forearm_link" pos="-0.425 0 0" gravcomp="1">
            <inertial pos="-0.1961 0 0" mass="2.846" diaginertia="0.0025 0.0385 0.0385"/>
            <joint name="elbow_joint" range="-3.141592653589793 3.141592653589793"/>
            <geom name="elbow_cap" class="ur5e_cap" type="cylinder" fromto="0 0 -0.055 0 0 0.055" size="0.052"/>
            <geom name="forearm_geom" type="capsule" fromto="-0.055 0 0 -0.345 0 0" size="0.038"/>

            <body name="wrist_1_link" pos="-0.3922 0 0" gravcomp="1">
              <inertial pos="0 0 0.067" mass="1.37" diaginertia="0.0027 0.0027 0.0013"/>
              <joint name="wrist_1_joint" class="ur5e_wrist" range="-6.283185307179586 6.283185307179586"/>
              <geom name="wrist_1_geom" class="ur5e_cap" type="cylinder" fromto="0 0 -0.045 0 0 0.095" size="0.045"/>

              <body name="wrist_2_link" pos="0 0 0.1333" quat="0.7071067811865476 0.7071067811865476 0 0" gravcomp="1">
                <inertial pos="0 0 0.05" mass="1.3" diaginertia="0.0018 0.0018 0.0013"/>
                <joint name="wrist_2_joint" class="ur5e_wrist" range="-6.283185307179586 6.283185307179586"/>
                <geom name="wrist_2_geom" class="ur5e_cap" type="cylinder" fromto="0 0 -0.045 0 0 0.06" size="0.045"/>

                <body name="wrist_3_link" pos="0 0 0.0997" quat="0.7071067811865476 -0.7071067811865476 0 0" gravcomp="1">
                  <inertial pos="0 0 0.075" mass="0.365" diaginertia="0.0003 0.0003 0.0002"/>
                  <joint name="wrist_3_joint" class="ur5e_wrist" range="-6.283185307179586 6.283185307179586"/>
                  <geom name="wrist_3_geom" type="cylinder" fromto="0 0 -0.045 0 0 0.085" size="0.045"/>
                  <geom name="flange_geom" type="cylinder" fromto="0 0 0.085 0 0 0.0996" size="0.032" material="ur_black"/>
                  <site name="flange" pos="0 0 0.0996"/>

                  <!-- Gripper: coupling, palm, two fingers sliding along the gripper's y axis.
                       A finger's inner face sits at |y| = its joint position, so the opening is
                       twice the joint position (0 to 0.1 m). -->
                  <body name="gripper" pos="0 0 0.0996" gravcomp="1">
                    <inertial pos="0 0 0.035" mass="0.6" diaginertia="0.0009 0.0004 0.0008"/>
                    <geom name="coupling_geom" type="cylinder" fromto="0 0 0 0 0 0.015" size="0.035" material="ur_black"/>
                    <geom name="palm_geom" type="box" pos="0 0 0.0375" size="0.03 0.068 0.0225" material="ur_black"/>
                    <site name="tcp" pos="0 0 0.114"/>

                    <body name="left_finger" pos="0 0 0.06" gravcomp="1">
                      <inertial pos="0 0.006 0.03" mass="0.05" diaginertia="0.00002 0.00002 0.000004"/>
                      <joint name="left_finger_joint" class="finger" axis="0 1 0" range="0 0.05"/>
                      <geom name="left_finger_geom" class="finger" type="box" pos="0 0.0065 0.024" size="0.011 0.0055 0.024"/>
                      <geom name="left_pad_geom" class="finger" type="box" pos="0 0.006 0.054" size="0.011 0.006 0.006" material="pad"
                            condim="4" priority="1" friction="1.2 0.01 0.0001" solref="0.002 1" solimp="0.998 0.999 0.001 0.5 2"/>
                    </body>
                    <body name="right_finger" pos="0 0 0.06" gravcomp="1">
                      <inertial pos="0 -0.006 0.03" mass="0.05" diaginertia="0.00002 0.00002 0.000004"/>
                      <joint name="right_finger_joint" class="finger" axis="0 -1 0" range="0 0.05"/>
                      <geom name="right_finger_geom" class="finger" type="box" pos="0 -0.0065 0.024" size="0.011 0.0055 0.024"/>
                      <geom name="right_pad_geom" class="finger" type="box" pos="0 -0.006 0.054" size="0.011 0.006 0.006" material="pad"
                            condim="4" priority="1" friction="1.2 0.01 0.0001" solref="0.002 1" solimp="0.998 0.999 0.001 0.5 2"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Position servos. UR5e torque limits: 150 N m (joints 1-3), 28 N m (wrist). Gravity is
       compensated (gravcomp on every moving body), so the servos only fight inertia and payload;
       robot_sim.executor leads each command by (kv/kp) * reference velocity, which turns the
       servo's damping into a PD on the velocity error. -->
  <!-- The fingers are coupled, as a parallel gripper's linkage couples them: they open and close
       symmetrically about the tcp, so a grasped part is held in place sideways along the closing
       axis; only the squeeze is force-limited. -->
  <equality>
    <joint name="finger_coupling" joint1="left_finger_joint" joint2="right_finger_joint" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.001 0.5 2"/>
  </equality>

  <actuator>
    <position name="shoulder_pan" joint="shoulder_pan_joint" kp="5000" kv="300" forcerange="-150 150" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="shoulder_lift" joint="shoulder_lift_joint" kp="5000" kv="300" forcerange="-150 150" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="elbow" joint="elbow_joint" kp="3000" kv="150" forcerange="-150 150" ctrlrange="-3.141592653589793 3.141592653589793"/>
    <position name="wrist_1" joint="wrist_1_joint" kp="1000" kv="40" forcerange="-28 28" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="wrist_2" joint="wrist_2_joint" kp="1000" kv="40" forcerange="-28 28" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="wrist_3" joint="wrist_3_joint" kp="500" kv="20" forcerange="-28 28" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="left_finger" joint="left_finger_joint" kp="10000" kv="100" forcerange="-40 40" ctrlrange="0 0.05"/>
    <position name="right_finger" joint="right_finger_joint" kp="10000" kv="100" forcerange="-40 40" ctrlrange="0 0.05"/>
  </actuator>
</mujoco>
