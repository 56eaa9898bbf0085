# Semantic annotation of tabletop.xml: object name -> class. Keys are MuJoCo body names;
# geoms attached directly to the world body are keyed by their geom name.
objects:
  floor: {class: floor}
  table: {class: table}
  box_1: {class: box}
  box_2: {class: box}
  box_3: {class: box}
  cup_1: {class: cup}
  bottle_1: {class: bottle}
  can_1: {class: can}
  fruit_1: {class: fruit}
  fruit_2: {class: fruit}
  cone_1: {class: cone}
  cone_2: {class: cone}
  cone_3: {class: cone}
