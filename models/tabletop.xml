<!--
  primscene table-top scene (MuJoCo 2.2.2). Units: metres, angles: degrees (robot/armar.xml
  assumes <compiler angle="degree"/>).
  Robot at the world origin (all joints 0, looking along +x). Table top at z = 0.75:
    table   top x 0.7..1.3, y -0.6..0.6, z 0.71..0.75 (+ 4 legs), one body
    on it (body = geom name for single-geom bodies; cones have body pos = centre of the base):
      box_1  0.12 x 0.08 x 0.16 at (0.95, 0.25), yaw 20      box_2  0.20 x 0.15 x 0.06 at (1.15, -0.30), yaw -15
      box_3  cube 0.06 at (0.85, -0.05), yaw 45              cup_1  cylinder r 0.04, h 0.12 at (0.90, -0.30)
      bottle_1 cylinder r 0.035, h 0.20 at (1.20, 0.10)      can_1  cylinder r 0.03, h 0.16, lying along y at (1.10, 0.45)
      fruit_1 sphere r 0.04 at (1.00, -0.10)                 fruit_2 sphere r 0.03 at (0.80, 0.40)
      cone_1 r 0.05, h 0.12 upright at (1.00, -0.47)         cone_2 r 0.06, h 0.08 upright at (0.80, 0.15)
      cone_3 r 0.04, h 0.12 lying on its side, base-centre at (1.15, -0.05, 0.7879),
             rotated 108.435 deg about y so that one generator lies on the table top.
  View the table: neck_pitch 35..45. Hands over the table front edge: see robot/armar.xml.
  Cones: mesh name starts with "cone"; vertex 0 = apex (0,0,h), then 48 base-ring vertices at z = 0.
  MuJoCo re-centres / re-orients meshes (geom_xpos = centre of mass); map mesh_vert through
  geom_xpos / geom_xmat to get world vertices.
-->
<mujoco model="tabletop">
  <compiler angle="degree"/>
  <statistic extent="3" center="0.8 0 0.8"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality offsamples="0" shadowsize="0"/>
  </visual>
  <asset>
    <mesh name="cone_1" vertex="0 0 0.12 0.05 0 0 0.049572 0.006526 0 0.048296 0.012941 0 0.046194 0.019134 0 0.043301 0.025 0 0.039668 0.030438 0 0.035355 0.035355 0 0.030438 0.039668 0 0.025 0.043301 0 0.019134 0.046194 0 0.012941 0.048296 0 0.006526 0.049572 0 0 0.05 0 -0.006526 0.049572 0 -0.012941 0.048296 0 -0.019134 0.046194 0 -0.025 0.043301 0 -0.030438 0.039668 0 -0.035355 0.035355 0 -0.039668 0.030438 0 -0.043301 0.025 0 -0.046194 0.019134 0 -0.048296 0.012941 0 -0.049572 0.006526 0 -0.05 0 0 -0.049572 -0.006526 0 -0.048296 -0.012941 0 -0.046194 -0.019134 0 -0.043301 -0.025 0 -0.039668 -0.030438 0 -0.035355 -0.035355 0 -0.030438 -0.039668 0 -0.025 -0.043301 0 -0.019134 -0.046194 0 -0.012941 -0.048296 0 -0.006526 -0.049572 0 0 -0.05 0 0.006526 -0.049572 0 0.012941 -0.048296 0 0.019134 -0.046194 0 0.025 -0.043301 0 0.030438 -0.039668 0 0.035355 -0.035355 0 0.039668 -0.030438 0 0.043301 -0.025 0 0.046194 -0.019134 0 0.048296 -0.012941 0 0.049572 -0.006526 0"/>
    <mesh name="cone_2" vertex="0 0 0.08 0.06 0 0 0.059487 0.007832 0 0.057956 0.015529 0 0.055433 0.022961 0 0.051962 0.03 0 0.047601 0.036526 0 0.042426 0.042426 0 0.036526 0.047601 0 0.03 0.051962 0 0.022961 0.055433 0 0.015529 0.057956 0 0.007832 0.059487 0 0 0.06 0 -0.007832 0.059487 0 -0.015529 0.057956 0 -0.022961 0.055433 0 -0.03 0.051962 0 -0.036526 0.047601 0 -0.042426 0.042426 0 -0.047601 0.036526 0 -0.051962 0.03 0 -0.055433 0.022961 0 -0.057956 0.015529 0 -0.059487 0.007832 0 -0.06 0 0 -0.059487 -0.007832 0 -0.057956 -0.015529 0 -0.055433 -0.022961 0 -0.051962 -0.03 0 -0.047601 -0.036526 0 -0.042426 -0.042426 0 -0.036526 -0.047601 0 -0.03 -0.051962 0 -0.022961 -0.055433 0 -0.015529 -0.057956 0 -0.007832 -0.059487 0 0 -0.06 0 0.007832 -0.059487 0 0.015529 -0.057956 0 0.022961 -0.055433 0 0.03 -0.051962 0 0.036526 -0.047601 0 0.042426 -0.042426 0 0.047601 -0.036526 0 0.051962 -0.03 0 0.055433 -0.022961 0 0.057956 -0.015529 0 0.059487 -0.007832 0"/>
    <mesh name="cone_3" vertex="0 0 0.12 0.04 0 0 0.039658 0.005221 0 0.038637 0.010353 0 0.036955 0.015307 0 0.034641 0.02 0 0.031734 0.02435 0 0.028284 0.028284 0 0.02435 0.031734 0 0.02 0.034641 0 0.015307 0.036955 0 0.010353 0.038637 0 0.005221 0.039658 0 0 0.04 0 -0.005221 0.039658 0 -0.010353 0.038637 0 -0.015307 0.036955 0 -0.02 0.034641 0 -0.02435 0.031734 0 -0.028284 0.028284 0 -0.031734 0.02435 0 -0.034641 0.02 0 -0.036955 0.015307 0 -0.038637 0.010353 0 -0.039658 0.005221 0 -0.04 0 0 -0.039658 -0.005221 0 -0.038637 -0.010353 0 -0.036955 -0.015307 0 -0.034641 -0.02 0 -0.031734 -0.02435 0 -0.028284 -0.028284 0 -0.02435 -0.031734 0 -0.02 -0.034641 0 -0.015307 -0.036955 0 -0.010353 -0.038637 0 -0.005221 -0.039658 0 0 -0.04 0 0.005221 -0.039658 0 0.010353 -0.038637 0 0.015307 -0.036955 0 0.02 -0.034641 0 0.02435 -0.031734 0 0.028284 -0.028284 0 0.031734 -0.02435 0 0.034641 -0.02 0 0.036955 -0.015307 0 0.038637 -0.010353 0 0.039658 -0.005221 0"/>
  </asset>
  <worldbody>
    <light name="light_main" pos="1 0 2.5" dir="0 0 -1" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <light name="light_side" pos="0 1.5 2" dir="0.4 -0.6 -0.7" directional="true" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
    <geom name="floor" type="plane" size="4 4 0.1" pos="0 0 0" contype="0" conaffinity="0" rgba="0.6 0.55 0.5 1"/>
    <body name="table" pos="1 0 0.73">
      <geom name="table_top" type="box" size="0.3 0.6 0.02" pos="0 0 0" contype="0" conaffinity="0" rgba="0.55 0.38 0.22 1"/>
      <geom name="table_leg_1" type="box" size="0.025 0.025 0.355" pos="-0.245 -0.545 -0.375" contype="0" conaffinity="0" rgba="0.5 0.34 0.2 1"/>
      <geom name="table_leg_2" type="box" size="0.025 0.025 0.355" pos="0.245 -0.545 -0.375" contype="0" conaffinity="0" rgba="0.5 0.34 0.2 1"/>
      <geom name="table_leg_3" type="box" size="0.025 0.025 0.355" pos="-0.245 0.545 -0.375" contype="0" conaffinity="0" rgba="0.5 0.34 0.2 1"/>
      <geom name="table_leg_4" type="box" size="0.025 0.025 0.355" pos="0.245 0.545 -0.375" contype="0" conaffinity="0" rgba="0.5 0.34 0.2 1"/>
    </body>
    <body name="box_1" pos="0.95 0.25 0.83" euler="0 0 20">
      <geom name="box_1" type="box" size="0.06 0.04 0.08" contype="0" conaffinity="0" rgba="0.85 0.65 0.1 1"/>
    </body>
    <body name="box_2" pos="1.15 -0.3 0.78" euler="0 0 -15">
      <geom name="box_2" type="box" size="0.1 0.075 0.03" contype="0" conaffinity="0" rgba="0.2 0.45 0.75 1"/>
    </body>
    <body name="box_3" pos="0.85 -0.05 0.78" euler="0 0 45">
      <geom name="box_3" type="box" size="0.03 0.03 0.03" contype="0" conaffinity="0" rgba="0.8 0.2 0.2 1"/>
    </body>
    <body name="cup_1" pos="0.9 -0.3 0.81">
      <geom name="cup_1" type="cylinder" size="0.04 0.06" contype="0" conaffinity="0" rgba="0.95 0.95 0.9 1"/>
    </body>
    <body name="bottle_1" pos="1.2 0.1 0.85">
      <geom name="bottle_1" type="cylinder" size="0.035 0.1" contype="0" conaffinity="0" rgba="0.2 0.55 0.3 1"/>
    </body>
    <body name="can_1" pos="1.1 0.45 0.78" euler="90 0 0">
      <geom name="can_1" type="cylinder" size="0.03 0.08" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
    </body>
    <body name="fruit_1" pos="1 -0.1 0.79">
      <geom name="fruit_1" type="sphere" size="0.04" contype="0" conaffinity="0" rgba="0.8 0.15 0.1 1"/>
    </body>
    <body name="fruit_2" pos="0.8 0.4 0.78">
      <geom name="fruit_2" type="sphere" size="0.03" contype="0" conaffinity="0" rgba="0.95 0.85 0.2 1"/>
    </body>
    <body name="cone_1" pos="1 -0.47 0.75">
      <geom name="cone_1" type="mesh" mesh="cone_1" contype="0" conaffinity="0" rgba="0.95 0.45 0.1 1"/>
    </body>
    <body name="cone_2" pos="0.8 0.15 0.75">
      <geom name="cone_2" type="mesh" mesh="cone_2" contype="0" conaffinity="0" rgba="0.6 0.2 0.7 1"/>
    </body>
    <body name="cone_3" pos="1.15 -0.05 0.787947" euler="0 108.4349 0">
      <geom name="cone_3" type="mesh" mesh="cone_3" contype="0" conaffinity="0" rgba="0.1 0.6 0.6 1"/>
    </body>
    <include file="robot/armar.xml"/>
  </worldbody>
</mujoco>
