# Tabletop: ARMAR-III in front of a table with boxes, cylinders, spheres and cones; both hands raised
# over the table's front edge (they come into view and are labelled as the robot). Objects can be
# added by configuration (type, size, pose) for randomised scenes: see scene.objects.
seed: 1
scene:
  model: ../../models/tabletop.xml
  objects:
    - {name: extra_box, class: box, type: box, size: [0.04, 0.03, 0.05], pos: [1.05, 0.05, 0.80], euler_deg: [0, 0, 35], rgba: [0.2, 0.4, 0.9, 1]}
    - {name: extra_cone, class: cone, type: cone, size: [0.04, 0.09], pos: [0.85, 0.28, 0.75], rgba: [0.9, 0.5, 0.1, 1]}
sensor:
  noise:
    enabled: true
trajectory:
  fixed_joints_deg:
    arm_l_shoulder_pitch: -75
    arm_l_shoulder_roll: -15
    arm_l_elbow: 30
    arm_l_wrist: 15
    arm_r_shoulder_pitch: -75
    arm_r_shoulder_roll: 15
    arm_r_elbow: 30
    arm_r_wrist: 15
  keyframes:
    - {view: 0, neck: [-25, 40, 0]}
    - {view: 9, neck: [25, 40, 0]}
