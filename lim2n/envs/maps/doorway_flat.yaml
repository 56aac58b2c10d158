# A 12 x 8 m flat of two rooms joined by one 0.9 m doorway (lim2n map format v2): a living
# room (x 0..6) and a bedroom (x 6..12) either side of a 0.1 m wall at x = 6 whose door spans
# y 3.55..4.45. The geometry is a Nav2 occupancy map, nav2/doorway_flat.yaml (written by
# nav2/make_doorway_flat.py, which also paints the laser-visible objects below into it); this
# file names things on it. Held out of training (configs/maps/suite/heldout.yaml).
name: doorway_flat
occupancy: nav2/doorway_flat.yaml
objects:
  - {name: shoe_rack, center: [0.5, 1.0], size: [0.6, 1.2], aliases: [shoe shelf]}
  - {name: loveseat, center: [2.5, 7.4], size: [1.8, 0.8], aliases: [small sofa, two-seater]}
  - {name: coffee_table, center: [2.5, 5.8], size: [1.0, 0.6], aliases: [low table]}
  - {name: media_console, center: [2.5, 0.35], size: [1.6, 0.4], aliases: [tv bench, television bench]}
  - {name: floor_rug, center: [2.5, 3.8], size: [2.0, 1.5], laser_visible: false, aliases: [rug, runner]}
  - {name: double_bed, center: [10.9, 4.0], size: [2.0, 1.6], aliases: [bed]}
  - {name: nightstand, center: [11.6, 5.3], size: [0.5, 0.5], aliases: [bedside table]}
  - {name: wardrobe, center: [8.5, 7.6], size: [2.0, 0.6], aliases: [closet]}
  - {name: writing_desk, center: [8.0, 0.45], size: [1.2, 0.6], aliases: [desk]}
  - {name: dresser, center: [11.6, 1.0], size: [0.5, 1.0], aliases: [chest of drawers]}
regions:
  - {name: living_room, polygon: [[0.0, 0.0], [6.0, 0.0], [6.0, 8.0], [0.0, 8.0]], aliases: [lounge, sitting room]}
  - {name: bedroom, polygon: [[6.0, 0.0], [12.0, 0.0], [12.0, 8.0], [6.0, 8.0]], aliases: [sleeping room]}
  - {name: doorway, center: [6.0, 4.0], size: [0.4, 0.9], aliases: [door]}
people:
  - {name: Sam, id: 1}
  - {name: Jordan, id: 2}
