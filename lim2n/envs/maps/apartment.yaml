# A 10 x 8 m apartment: living room, dining area and a kitchen corner, in metres.
# The layout of the paper's static scenario (a home with a fridge, a bookshelf, a sofa,
# a glass cabinet, a box to keep clear of and a carpet the laser cannot see).
name: apartment
size: [10.0, 8.0]
walls:
  - [[6.0, 8.0], [6.0, 5.6]]       # kitchen divider
  - [[8.2, 5.6], [10.0, 5.6]]      # kitchen front wall; the kitchen opens between x 6.0 and 8.2
objects:
  - {name: fridge, center: [9.6, 7.35], size: [0.7, 0.7], aliases: [refrigerator]}
  - {name: kitchen_counter, center: [7.4, 7.7], size: [1.8, 0.6], aliases: [counter, kitchen]}
  - {name: dining_table, center: [4.0, 6.3], size: [1.4, 0.9], aliases: [table]}
  - {name: sofa, center: [1.3, 7.0], size: [2.0, 0.9], aliases: [couch, settee]}
  - {name: bookshelf, center: [0.22, 3.6], size: [0.4, 1.6], aliases: [bookcase, shelf, shelves]}
  - {name: tv_stand, center: [5.0, 0.28], size: [1.6, 0.5], aliases: [tv, television]}
  - {name: glass_cabinet, center: [9.72, 2.6], size: [0.5, 1.2], aliases: [cabinet, display cabinet, vitrine]}
  - {name: armchair, center: [2.4, 1.2], size: [0.8, 0.8], yaw: 0.4, aliases: [chair]}
  - {name: box, center: [7.2, 3.8], size: [0.6, 0.6], aliases: [crate, package]}
  - {name: carpet, center: [2.6, 4.2], size: [2.0, 1.4], laser_visible: false, aliases: [rug, mat]}
people:
  - {name: Robin, id: 1}
  - {name: Alex, id: 2}
