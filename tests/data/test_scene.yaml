# Renderer test scene: the robot at the origin looking along +x with the neck pitched down 20 deg.
seed: 7
scene:
  model: ../../models/test_scene.xml
sensor:
  noise:
    enabled: false
trajectory:
  keyframes:
    - view: 0
      neck: [0, 20, 0]
    - view: 3
      base: [0.2, 0.1, 10]
      neck: [5, 25, 0]
