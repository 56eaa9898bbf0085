# Reduced kitchen run for the metric regression test (tests/regression/): the same scene, sensor
# and pipeline defaults as kitchen58.yaml, 8 views of its first two scan segments.
seed: 1
scene:
  model: ../../models/kitchen.xml
sensor:
  noise:
    enabled: true
trajectory:
  keyframes:
    - {view: 0, base: [1.7, 1.5, 180], neck: [-50, 35, 0]}
    - {view: 3, base: [1.7, 1.5, 180], neck: [50, 35, 0]}
    - {view: 4, base: [1.7, 2.3, 90],  neck: [60, 35, 0]}
    - {view: 7, base: [1.7, 2.3, 90],  neck: [-60, 35, 0]}
experiment:
  snapshot_views: [3, 7]  # 3: drawn while view 4 is perceived; 7: after the last view
  plots: false
