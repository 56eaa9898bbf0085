<!--
  primscene renderer unit-test scene (MuJoCo 2.2.2).
  Robot at the world origin (all joints 0), head camera head_rgbd looking along +x.
  Each object is one body holding one geom of the SAME name (body box_a / geom box_a, ...).
    floor   plane z = 0 (world geom)
    wall    box, front face at x = 3.0, y -3..3, z 0..2.5
    box_a   box half-extents 0.2 0.15 0.25 at (1.6, 0.35), rotated 30 deg about z, on the floor
    cyl_a   cylinder r 0.1, half-height 0.2, upright at (1.7, -0.4), on the floor
    ball_a  sphere r 0.15 at (2.2, -0.05), resting on the floor (centre z 0.15)
    cone_a  cone r 0.12, h 0.3, base on the floor centred at (1.8, -0.75), apex (1.8, -0.75, 0.3)
    cyl_b   cylinder r 0.08, half-height 0.25, axis along y, lying on the floor at (2.4, 0.7)
  All object centres project into the 640x480 image (fovy 45) with neck_pitch = 20 deg.
  NOTE: cyl_a is at x = 1.7, not 1.4: at x = 1.4 its centre projects to v = 525 (below the image)
  with neck_pitch 20; it would need neck_pitch >= ~26 deg. Lowest centre now: box_a / cone_a at v ~ 461.
  Cones: mesh name starts with "cone"; vertex 0 = apex (0,0,h), then 48 base-ring vertices at z = 0
  (MuJoCo builds the convex hull; it re-centres the mesh, but the geom pos/quat still place the
  frame the vertices were written in, so the base sits at the geom's pos).
  Angles in degrees (robot/armar.xml assumes this).
-->
<mujoco model="test_scene">
  <compiler angle="degree"/>
  <statistic extent="4" center="1.5 0 0.8"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality offsamples="0" shadowsize="0"/>
  </visual>
  <asset>
    <mesh name="cone_a" vertex="0 0 0.3 0.120000 0.000000 0 0.118973 0.015663 0 0.115911 0.031058 0 0.110866 0.045922 0 0.103923 0.060000 0 0.095202 0.073051 0 0.084853 0.084853 0 0.073051 0.095202 0 0.060000 0.103923 0 0.045922 0.110866 0 0.031058 0.115911 0 0.015663 0.118973 0 0.000000 0.120000 0 -0.015663 0.118973 0 -0.031058 0.115911 0 -0.045922 0.110866 0 -0.060000 0.103923 0 -0.073051 0.095202 0 -0.084853 0.084853 0 -0.095202 0.073051 0 -0.103923 0.060000 0 -0.110866 0.045922 0 -0.115911 0.031058 0 -0.118973 0.015663 0 -0.120000 0.000000 0 -0.118973 -0.015663 0 -0.115911 -0.031058 0 -0.110866 -0.045922 0 -0.103923 -0.060000 0 -0.095202 -0.073051 0 -0.084853 -0.084853 0 -0.073051 -0.095202 0 -0.060000 -0.103923 0 -0.045922 -0.110866 0 -0.031058 -0.115911 0 -0.015663 -0.118973 0 0.000000 -0.120000 0 0.015663 -0.118973 0 0.031058 -0.115911 0 0.045922 -0.110866 0 0.060000 -0.103923 0 0.073051 -0.095202 0 0.084853 -0.084853 0 0.095202 -0.073051 0 0.103923 -0.060000 0 0.110866 -0.045922 0 0.115911 -0.031058 0 0.118973 -0.015663 0"/>
  </asset>
  <worldbody>
    <light name="light_main" pos="1.5 0 3" dir="0 0 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <light name="light_fill" pos="0 2 2.5" dir="0.5 -0.6 -0.6" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="5 5 0.1" pos="0 0 0" contype="0" conaffinity="0" rgba="0.6 0.55 0.5 1"/>
    <body name="wall" pos="3.05 0 1.25">
      <geom name="wall" type="box" size="0.05 3 1.25" contype="0" conaffinity="0" rgba="0.9 0.88 0.82 1"/>
    </body>
    <body name="box_a" pos="1.6 0.35 0.25" euler="0 0 30">
      <geom name="box_a" type="box" size="0.2 0.15 0.25" contype="0" conaffinity="0" rgba="0.8 0.3 0.2 1"/>
    </body>
    <body name="cyl_a" pos="1.7 -0.4 0.2">
      <geom name="cyl_a" type="cylinder" size="0.1 0.2" contype="0" conaffinity="0" rgba="0.2 0.5 0.8 1"/>
    </body>
    <body name="ball_a" pos="2.2 -0.05 0.15">
      <geom name="ball_a" type="sphere" size="0.15" contype="0" conaffinity="0" rgba="0.9 0.7 0.1 1"/>
    </body>
    <body name="cone_a" pos="1.8 -0.75 0">
      <geom name="cone_a" type="mesh" mesh="cone_a" contype="0" conaffinity="0" rgba="0.95 0.45 0.1 1"/>
    </body>
    <body name="cyl_b" pos="2.4 0.7 0.08" euler="90 0 0">
      <geom name="cyl_b" type="cylinder" size="0.08 0.25" contype="0" conaffinity="0" rgba="0.3 0.7 0.3 1"/>
    </body>
    <include file="robot/armar.xml"/>
  </worldbody>
</mujoco>
