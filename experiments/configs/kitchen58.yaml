# The 58-view kitchen sequence (Grotz et al., experiment IV-A, Figs. 6-8): ARMAR-III walks through
# the kitchen and scans it with its head (Xtion Pro, 640x480). Most of the kitchen is covered
# after 30-40 views; the remaining views revisit it from other positions.
# Angles in degrees, positions in metres. Paths are relative to this file.
seed: 1
scene:
  model: ../../models/kitchen.xml
  robot_base_body: armar_base
  camera: head_rgbd
  width_px: 640
  height_px: 480
sensor:
  noise:
    enabled: true
trajectory:
  period_s: 1.0
  # base: [x, y, yaw]; neck: [yaw, pitch, roll] (pitch > 0 looks down; yaw > 0 turns left).
  keyframes:
    # A: in front of the west counter (cooktop, oven, drawers), then its upper cabinets.
    - {view: 0,  base: [1.7, 1.5, 180], neck: [-50, 35, 0]}
    - {view: 6,  base: [1.7, 1.5, 180], neck: [50, 35, 0]}
    - {view: 7,  base: [1.7, 1.5, 180], neck: [40, 5, 0]}
    - {view: 9,  base: [1.7, 1.5, 180], neck: [-40, 5, 0]}
    # B: the north counter (sink, drawers, dishwasher), west to east, then its upper cabinets.
    - {view: 10, base: [1.7, 2.3, 90],  neck: [60, 35, 0]}
    - {view: 17, base: [1.7, 2.3, 90],  neck: [-60, 35, 0]}
    - {view: 18, base: [1.7, 2.3, 90],  neck: [-50, 5, 0]}
    - {view: 21, base: [1.7, 2.3, 90],  neck: [60, 5, 0]}
    # C: further east along the north counter: dishwasher, fridge, bin.
    - {view: 22, base: [2.9, 2.3, 90],  neck: [50, 30, 0]}
    - {view: 28, base: [2.9, 2.3, 90],  neck: [-70, 30, 0]}
    - {view: 31, base: [2.9, 2.3, 90],  neck: [40, 0, 0]}
    # D: turn round to the dining table and chairs.
    - {view: 32, base: [3.7, 2.3, 0],   neck: [30, 30, 0]}
    - {view: 33, base: [3.7, 2.3, -90], neck: [60, 30, 0]}
    - {view: 37, base: [3.7, 2.3, -90], neck: [-60, 30, 0]}
    # E: from the south-west, the table's far side, the south and east walls.
    - {view: 38, base: [2.0, 1.0, 30],  neck: [-40, 25, 0]}
    - {view: 41, base: [2.0, 1.0, 30],  neck: [50, 25, 0]}
    # F: revisit the counters from other positions (the model is refined, little new is added).
    - {view: 42, base: [1.8, 1.2, 180], neck: [-40, 30, 0]}
    - {view: 46, base: [1.8, 1.2, 180], neck: [40, 30, 0]}
    - {view: 47, base: [1.6, 2.0, 135], neck: [-40, 35, 0]}
    - {view: 51, base: [1.6, 2.0, 135], neck: [50, 35, 0]}
    - {view: 52, base: [2.3, 2.3, 90],  neck: [40, 40, 0]}
    - {view: 57, base: [2.3, 2.3, 90],  neck: [-40, 40, 0]}
