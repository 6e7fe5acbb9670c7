<!--
  The work cell: the UR5e of ur5e.xml mounted on a table whose top surface is the world's z = 0,
  a floor, lights without shadows (shadow maps are ~30x slower on OSMesa) and named cameras.
  robot_sim.arm loads this file with mujoco.MjSpec and adds one free body per part.

  Collision bits: table and floor contype=1 conaffinity=6 (they touch parts, bit 1, and the arm,
  bit 2, never each other).
-->
<mujoco model="ur5e_scene">
  <include file="ur5e.xml"/>

  <statistic center="0.4 0 0.2" extent="1.0"/>
  <!-- Parts are unions of many convex pieces: room for their contacts. -->
  <size memory="256M"/>

  <visual>
    <global offwidth="640" offheight="480" azimuth="150" elevation="-25"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="20"/>
  </visual>

  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.30 0.32 0.35" rgb2="0.24 0.26 0.28" width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="6 6" reflectance="0"/>
    <material name="table_mat" rgba="0.62 0.50 0.38 1" specular="0.1"/>
    <material name="table_leg_mat" rgba="0.30 0.30 0.32 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.6 -0.6 2.2" dir="-0.2 0.25 -1" directional="true" castshadow="false" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="-1.0 1.0 2.0" dir="0.5 -0.4 -1" directional="true" castshadow="false" diffuse="0.25 0.25 0.25"/>

    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.05" material="floor_mat" contype="1" conaffinity="6"/>
    <!-- Table top: its upper face is z = 0, where the robot base and the parts stand. -->
    <geom name="table" type="box" pos="0.3 0 -0.02" size="0.65 0.6 0.02" material="table_mat" contype="1" conaffinity="6"
          friction="0.8 0.005 0.0001"/>
    <geom name="table_leg_1" type="box" pos="-0.3 -0.55 -0.39" size="0.03 0.03 0.35" material="table_leg_mat" contype="1" conaffinity="6"/>
    <geom name="table_leg_2" type="box" pos="0.9 -0.55 -0.39" size="0.03 0.03 0.35" material="table_leg_mat" contype="1" conaffinity="6"/>
    <geom name="table_leg_3" type="box" pos="0.9 0.55 -0.39" size="0.03 0.03 0.35" material="table_leg_mat" contype="1" conaffinity="6"/>
    <geom name="table_leg_4" type="box" pos="-0.3 0.55 -0.39" size="0.03 0.03 0.35" material="table_leg_mat" contype="1" conaffinity="6"/>

    <!-- overview: the whole cell for the video; top: straight down on the work area;
         closeup: the assembly spot (robot_sim.executor.T_WORLD_ASSEMBLY). -->
    <camera name="overview" pos="1.2 -0.72 0.8" xyaxes="0.6508 0.7593 0 -0.3525 0.3022 0.8857" fovy="45"/>
    <camera name="top" pos="0.48 0.05 1.2" xyaxes="0 -1 0 1 0 0" fovy="45"/>
    <camera name="closeup" pos="0.78 -0.12 0.28" xyaxes="0.7526 0.6585 0 -0.3338 0.3814 0.8620" fovy="40"/>
  </worldbody>

  <keyframe>
    <!-- home: tool pointing straight down above the work area, fingers open. -->
    <key name="home" qpos="0 -1.5708 1.5708 -1.5708 -1.5708 0 0.05 0.05" ctrl="0 -1.5708 1.5708 -1.5708 -1.5708 0 0.05 0.05"/>
  </keyframe>
</mujoco>
