<!--
  ARMAR-III-like robot for primscene, MJCF include file (MuJoCo 2.2.2).

  Use inside a scene's <worldbody>:   <include file="robot/armar.xml"/>
  ASSUMES <compiler angle="degree"/> in the including scene (joint ranges and
  euler angles here are in degrees).

  Kinematics only: every geom has contype="0" conaffinity="0"; nothing collides.
  The base stays at the world origin; it is moved by its joints base_x, base_y
  (slides, metres) and base_yaw (hinge about z).

  Heights with all joints at 0 (world z):
    base platform (cylinder r 0.35)   0.00 .. 0.30
    base body (box)                   0.30 .. 0.70
    torso (torso_yaw at z 0.70)       0.70 .. 1.30, shoulders at z 1.20, y = +-0.27
    neck_1 (neck_yaw)       at z 1.30
    neck_2 (neck_pitch, +y) at z 1.40   positive pitch = look DOWN
    head   (neck_roll, +x)  at z 1.45
    camera head_rgbd: optical centre at (0.105, 0, 1.55), looks along +x,
                      image x = -y (robot's right), image y = +z; fovy 45 deg.
  The camera is >= 2.5 cm in front of every head geom (head_skull front at
  x = 0.06, head_xtion front at x = 0.08 in the head frame; camera at x = 0.105).

  Arms hang down at zero joints. Shoulder pitch is about +y: negative = arm
  forward. Shoulder roll is about the (pitched) x axis: with the arm forward it
  swings the arm sideways; negative roll moves the LEFT arm inwards (-y), positive
  the right one. Elbow and wrist are about +y too (positive bends the forearm/hand
  back down once the upper arm points forward). "Hands over the table" (checked by
  projecting the hand-box centres into head_rgbd, 640x480):
    A: shoulder_pitch -75, shoulder_roll -15 (l) / +15 (r), elbow 30, wrist 15:
       hand-box centres (0.51, +-0.11, 0.86), tips ~0.78 m high; in view for neck_pitch 40..45.
    B: shoulder_pitch -80, shoulder_roll -12 (l) / +12 (r), elbow 30, wrist 20:
       hand-box centres (0.54, +-0.15, 0.90); in view for neck_pitch 35..45.
  Link lengths: upper arm 0.30, forearm 0.28, hand 0.16 (box geoms
  arm_*_upper_geom, arm_*_fore_geom, arm_*_hand_geom).
-->
<mujoco>
  <body name="armar_base" pos="0 0 0">
    <joint name="base_x" type="slide" axis="1 0 0" pos="0 0 0"/>
    <joint name="base_y" type="slide" axis="0 1 0" pos="0 0 0"/>
    <joint name="base_yaw" type="hinge" axis="0 0 1" pos="0 0 0"/>
    <geom name="base_platform" type="cylinder" size="0.35 0.15" pos="0 0 0.15" contype="0" conaffinity="0" rgba="0.55 0.55 0.58 1"/>
    <geom name="base_body" type="box" size="0.16 0.2 0.2" pos="-0.03 0 0.5" contype="0" conaffinity="0" rgba="0.85 0.85 0.87 1"/>

    <body name="torso" pos="0 0 0.7">
      <joint name="torso_yaw" type="hinge" axis="0 0 1" pos="0 0 0" range="-90 90" limited="true"/>
      <geom name="torso_hip" type="box" size="0.1 0.15 0.08" pos="0 0 0.08" contype="0" conaffinity="0" rgba="0.6 0.6 0.62 1"/>
      <geom name="torso_chest" type="box" size="0.11 0.19 0.17" pos="0 0 0.33" contype="0" conaffinity="0" rgba="0.9 0.9 0.92 1"/>
      <geom name="torso_shoulders" type="box" size="0.08 0.22 0.05" pos="0 0 0.55" contype="0" conaffinity="0" rgba="0.8 0.8 0.82 1"/>

      <body name="neck_1" pos="0 0 0.6">
        <joint name="neck_yaw" type="hinge" axis="0 0 1" pos="0 0 0" range="-80 80" limited="true"/>
        <geom name="neck_1_geom" type="box" size="0.04 0.04 0.05" pos="0 0 0.05" contype="0" conaffinity="0" rgba="0.5 0.5 0.52 1"/>
        <body name="neck_2" pos="0 0 0.1">
          <joint name="neck_pitch" type="hinge" axis="0 1 0" pos="0 0 0" range="-30 60" limited="true"/>
          <geom name="neck_2_geom" type="box" size="0.03 0.05 0.025" pos="0 0 0.025" contype="0" conaffinity="0" rgba="0.5 0.5 0.52 1"/>
          <body name="head" pos="0 0 0.05">
            <joint name="neck_roll" type="hinge" axis="1 0 0" pos="0 0 0" range="-30 30" limited="true"/>
            <geom name="head_skull" type="box" size="0.07 0.09 0.08" pos="-0.01 0 0.08" contype="0" conaffinity="0" rgba="0.92 0.92 0.94 1"/>
            <!-- Xtion sensor body: behind the camera point, partly inside the skull -->
            <geom name="head_xtion" type="box" size="0.02 0.09 0.015" pos="0.06 0 0.1" contype="0" conaffinity="0" rgba="0.15 0.15 0.15 1"/>
            <camera name="head_rgbd" pos="0.105 0 0.1" xyaxes="0 -1 0 0 0 1" fovy="45"/>
          </body>
        </body>
      </body>

      <!-- left arm (+y) -->
      <body name="arm_l_upper" pos="0 0.27 0.5">
        <joint name="arm_l_shoulder_pitch" type="hinge" axis="0 1 0" pos="0 0 0" range="-180 90" limited="true"/>
        <joint name="arm_l_shoulder_roll" type="hinge" axis="1 0 0" pos="0 0 0" range="-90 90" limited="true"/>
        <geom name="arm_l_upper_geom" type="box" size="0.045 0.045 0.14" pos="0 0 -0.15" contype="0" conaffinity="0" rgba="0.88 0.88 0.9 1"/>
        <body name="arm_l_fore" pos="0 0 -0.3">
          <joint name="arm_l_elbow" type="hinge" axis="0 1 0" pos="0 0 0" range="-150 150" limited="true"/>
          <geom name="arm_l_fore_geom" type="box" size="0.04 0.04 0.13" pos="0 0 -0.14" contype="0" conaffinity="0" rgba="0.7 0.7 0.72 1"/>
          <body name="arm_l_hand" pos="0 0 -0.28">
            <joint name="arm_l_wrist" type="hinge" axis="0 1 0" pos="0 0 0" range="-90 90" limited="true"/>
            <geom name="arm_l_hand_geom" type="box" size="0.03 0.05 0.075" pos="0 0 -0.085" contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
          </body>
        </body>
      </body>

      <!-- right arm (-y) -->
      <body name="arm_r_upper" pos="0 -0.27 0.5">
        <joint name="arm_r_shoulder_pitch" type="hinge" axis="0 1 0" pos="0 0 0" range="-180 90" limited="true"/>
        <joint name="arm_r_shoulder_roll" type="hinge" axis="1 0 0" pos="0 0 0" range="-90 90" limited="true"/>
        <geom name="arm_r_upper_geom" type="box" size="0.045 0.045 0.14" pos="0 0 -0.15" contype="0" conaffinity="0" rgba="0.88 0.88 0.9 1"/>
        <body name="arm_r_fore" pos="0 0 -0.3">
          <joint name="arm_r_elbow" type="hinge" axis="0 1 0" pos="0 0 0" range="-150 150" limited="true"/>
          <geom name="arm_r_fore_geom" type="box" size="0.04 0.04 0.13" pos="0 0 -0.14" contype="0" conaffinity="0" rgba="0.7 0.7 0.72 1"/>
          <body name="arm_r_hand" pos="0 0 -0.28">
            <joint name="arm_r_wrist" type="hinge" axis="0 1 0" pos="0 0 0" range="-90 90" limited="true"/>
            <geom name="arm_r_hand_geom" type="box" size="0.03 0.05 0.075" pos="0 0 -0.085" contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
