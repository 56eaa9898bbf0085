# Tabletop at manipulation range: tabletop.yaml's scene, arms and objects with ARMAR-III 0.3 m
# closer to the table and its head pitched further down, so that the objects lie 0.6-0.9 m from
# the camera (near the sensor's 0.45 m minimum range), where the second paper's robot perceives
# what it grasps. Checks the front end near the sensor (see segment.organized's
# cluster_min_distance_m).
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
    - {view: 0, base: [0.3, 0, 0], neck: [-30, 50, 0]}
    - {view: 9, base: [0.3, 0, 0], neck: [30, 50, 0]}
