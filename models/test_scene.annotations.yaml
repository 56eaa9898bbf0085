# Semantic annotation of test_scene.xml: object name -> class. Keys are MuJoCo body names;
# geoms attached directly to the world body are keyed by their geom name.
objects:
  floor: {class: floor}
  wall: {class: wall}
  box_a: {class: box}
  cyl_a: {class: cylinder}
  ball_a: {class: sphere}
  cone_a: {class: cone}
  cyl_b: {class: cylinder}
