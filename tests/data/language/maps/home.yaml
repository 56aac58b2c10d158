# A 12 x 9 m family home for the language corpus (lim2n map format v2): a living room with
# three chairs (chair 1, chair 2 and a baby chair) so "the chair" is ambiguous, three tables
# ("the table" too), a dining room, a kitchen with a spill on the floor, and a study.
name: home
size: [12.0, 9.0]
walls:
  - [[6.0, 9.0], [6.0, 7.2]]       # study | kitchen partition
  - [[0.0, 5.0], [2.0, 5.0]]       # living room | study, a short piece
objects:
  - {name: couch, center: [1.2, 3.8], size: [2.0, 0.9], aliases: [sofa, settee]}
  - {name: chair_1, center: [3.0, 1.0], size: [0.5, 0.5], aliases: [first chair, chair one]}
  - {name: chair_2, center: [4.2, 1.0], size: [0.5, 0.5], aliases: [second chair, chair two]}
  - {name: baby_chair, center: [5.2, 3.6], size: [0.5, 0.5], aliases: [high chair, highchair]}
  - {name: side_table, center: [3.0, 4.3], size: [0.6, 0.6], aliases: [end table]}
  - {name: piano, center: [0.5, 1.2], size: [0.7, 1.5]}
  - {name: vase, center: [5.6, 0.4], size: [0.3, 0.3], aliases: [flower vase]}
  - {name: rug, center: [3.6, 2.4], size: [1.8, 1.2], laser_visible: false, aliases: [carpet, mat]}
  - {name: dining_table, center: [9.0, 2.5], size: [1.6, 1.0], aliases: [big table]}
  - {name: center_table, center: [7.2, 4.0], size: [0.6, 0.6], aliases: [centre table, coffee table]}
  - {name: cupboard, center: [11.7, 2.5], size: [0.5, 1.2], aliases: [cabinet]}
  - {name: stove, center: [11.6, 8.0], size: [0.7, 0.7], aliases: [cooker, range]}
  - {name: fridge, center: [7.0, 8.6], size: [0.7, 0.7], aliases: [refrigerator]}
  - {name: sink, center: [9.0, 8.7], size: [0.8, 0.5], aliases: [kitchen sink]}
  - {name: counter, center: [9.6, 5.8], size: [1.4, 0.5], aliases: [worktop]}
  - {name: drawer, center: [11.7, 6.2], size: [0.5, 0.8], aliases: [drawers, chest of drawers]}
  - {name: puddle, center: [8.4, 6.8], size: [0.8, 0.6], laser_visible: false, aliases: [spill, water]}
  - {name: desk, center: [2.0, 8.6], size: [1.4, 0.7], aliases: [writing desk]}
  - {name: bookshelf, center: [0.25, 7.0], size: [0.4, 1.6], aliases: [bookcase]}
  - {name: lamp, center: [4.5, 8.6], size: [0.4, 0.4], aliases: [floor lamp]}
regions:
  - {name: living_room, polygon: [[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0]], aliases: [family room, sitting room]}
  - {name: dining_room, polygon: [[6.0, 0.0], [12.0, 0.0], [12.0, 5.0], [6.0, 5.0]], aliases: [dining area]}
  - {name: kitchen, polygon: [[6.0, 5.0], [12.0, 5.0], [12.0, 9.0], [6.0, 9.0]], aliases: [cooking area]}
  - {name: study, polygon: [[0.0, 5.0], [6.0, 5.0], [6.0, 9.0], [0.0, 9.0]], aliases: [office]}
people:
  - {name: Jamie, id: 3}
  - {name: Taylor, id: 4}
  - {name: Michael, id: 5}
  - {name: Sam, id: 7}
