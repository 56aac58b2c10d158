# A 12 x 10 m L-shaped flat (lim2n map format v2): the top-right 6 x 4.5 m (x 6..12,
# y 5.5..10) belongs to the neighbours, walled off. A 1.5 m corridor runs the length of the
# L (y 4.0..5.5) with a 1.0 m door to each room: the living room (x 0..6) and the bedroom
# (x 6..12) below it, the kitchen (x 0..6, y 5.5..10) above it. Held out of training
# (configs/maps/suite/heldout.yaml).
name: l_flat
size: [12.0, 10.0]
walls:
  - [[6.0, 10.0], [6.0, 5.5], [12.0, 5.5]]   # the neighbours' flat: the notch of the L
  - [[0.0, 5.5], [4.0, 5.5]]                 # kitchen | corridor; the door is x 4.0..5.0
  - [[5.0, 5.5], [6.0, 5.5]]
  - [[0.0, 4.0], [2.0, 4.0]]                 # living room | corridor; door x 2.0..3.0
  - [[3.0, 4.0], [9.0, 4.0]]                 # bedroom | corridor; door x 9.0..10.0
  - [[10.0, 4.0], [12.0, 4.0]]
  - [[6.0, 0.0], [6.0, 4.0]]                 # living room | bedroom
objects:
  - {name: cooker, center: [0.35, 8.5], size: [0.6, 0.7], aliases: [stove, oven]}
  - {name: sink_unit, center: [2.0, 9.65], size: [1.2, 0.6], aliases: [sink]}
  - {name: breakfast_bar, center: [3.5, 7.5], size: [1.4, 0.6], aliases: [bar]}
  - {name: pantry, center: [5.65, 9.4], size: [0.6, 1.0], aliases: [larder]}
  - {name: recliner, center: [1.0, 1.0], size: [0.9, 0.9], aliases: [reclining chair]}
  - {name: entertainment_unit, center: [3.5, 0.3], size: [1.8, 0.45], aliases: [media unit]}
  - {name: corner_sofa, center: [5.2, 2.3], size: [1.0, 2.0], aliases: [sofa bed]}
  - {name: linen_closet, center: [11.65, 2.0], size: [0.6, 2.0], aliases: [closet, linen cupboard]}
  - {name: single_bed, center: [7.2, 0.6], size: [2.0, 0.9], aliases: [bed]}
  - {name: chest_of_drawers, center: [9.5, 0.3], size: [1.0, 0.45], aliases: [drawers]}
  - {name: boot_bench, center: [0.3, 4.75], size: [0.4, 1.0], aliases: [shoe bench]}
  - {name: hall_runner, center: [7.0, 4.75], size: [3.0, 0.8], laser_visible: false, aliases: [runner, hall rug]}
regions:
  - {name: corridor, polygon: [[0.0, 4.0], [12.0, 4.0], [12.0, 5.5], [0.0, 5.5]], aliases: [hallway, hall]}
  - {name: living_room, polygon: [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]], aliases: [lounge]}
  - {name: bedroom, polygon: [[6.0, 0.0], [12.0, 0.0], [12.0, 4.0], [6.0, 4.0]], aliases: [sleeping room]}
  - {name: kitchen, polygon: [[0.0, 5.5], [6.0, 5.5], [6.0, 10.0], [0.0, 10.0]], aliases: [cooking area]}
people:
  - {name: Maya, id: 1}
  - {name: Theo, id: 2}
  - {name: Noor, id: 3}
