# The benchmark tests of the held-out "l_flat" map (an L-shaped flat: living room and bedroom
# along the south, a 1.5 m corridor across the middle, the kitchen in the north-west), written
# the way tests.yaml writes the apartment's: the six kinds, a following and a guiding test, and
# three walkers. The schema is tests.yaml's (see its header).
#
# The map's only laser-invisible object, the hall runner, spans the corridor between x 5.5 and
# 8.5 with 0.35 m to either wall: no robot crosses the corridor there without touching it, and
# no route that stays off it comes near it. So the potential obstacles of tests 2 and 5 are
# spills the user circles on the sketch, not the runner.
#
# The doors are 1.0 m: a Social Force walker at 0.5-0.7 m/s stalls in front of one (the two
# door jambs push back harder than its goal pulls), an ORCA one walks through. So the walkers
# keep to one room or the corridor each, and the VIPs of the following and guiding tests walk
# by ORCA (a VIP's policy is not drawn per seed).
map: l_flat
# The corridor (10), the kitchen (11) and the living room (12): each crosses the routes of
# the tests that go through its part of the flat.
walkers:
  - {id: 10, position: [8.4, 4.75], route: [[2.4, 4.75], [8.4, 4.75]], speed: 0.7}
  - {id: 11, position: [1.3, 6.6], route: [[4.9, 6.6], [1.3, 6.6]], speed: 0.6, policy: orca}
  - {id: 12, position: [4.1, 2.9], route: [[0.9, 2.9], [4.1, 2.9]], speed: 0.5}
tests:
  - id: 1
    name: plain point-to-point, living room to the kitchen through two doors
    start: [1.4, 2.6, 1.57]
    instruction: Head over to the pantry.
    expected:
      task: goto
      goal: {name: pantry, xy: [5.35, 8.35]}
  - id: 2
    name: a circled spill on the direct path across the living room
    start: [0.8, 3.3, -0.6]
    instruction: Drive to the media unit, and keep out of what I circled.
    sketch:
      # A closed loop drawn round spilt juice between the door and the media unit.
      strokes:
        - [[1.65, 2.25], [1.78, 2.0], [2.1, 1.9], [2.42, 2.0], [2.55, 2.25], [2.42, 2.5], [2.1, 2.6], [1.78, 2.5], [1.66, 2.27]]
      clicks: []
    expected:
      task: goto
      goal: {name: entertainment_unit, xy: [3.5, 1.08]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[1.65, 2.25], [1.78, 2.0], [2.1, 1.9], [2.42, 2.0], [2.55, 2.25], [2.42, 2.5], [2.1, 2.6], [1.78, 2.5]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: spill, polygon: [[1.6, 2.25], [1.74, 1.96], [2.1, 1.85], [2.46, 1.96], [2.6, 2.25], [2.46, 2.54], [2.1, 2.65], [1.74, 2.54]]}
  - id: 3
    name: safety zone round the breakfast bar on the way to the cooker
    start: [5.2, 4.75, 2.36]
    start_spread: 0.3
    instruction: Take me to the stove, staying half a metre clear of the breakfast bar.
    expected:
      task: goto
      goal: {name: cooker, xy: [1.2, 8.5]}
      constraints:
        - {kind: safety_zone, name: breakfast_bar, margin: 0.5, polygon: [[2.8, 7.2], [4.2, 7.2], [4.2, 7.8], [2.8, 7.8]]}
    truth:
      hazards:
        - {kind: safety_zone, name: breakfast_bar, margin: 0.5, polygon: [[2.8, 7.2], [4.2, 7.2], [4.2, 7.8], [2.8, 7.8]]}
  - id: 4
    name: a route that must pass by the boot bench at the corridor's end
    start: [4.5, 6.5, -1.57]
    instruction: Make your way to the recliner, and pass the boot bench on the way.
    expected:
      task: goto
      goal: {name: recliner, xy: [1.0, 2.0]}
      via:
        - {name: boot_bench, xy: [1.05, 4.75]}
    truth:
      checkpoints:
        - {name: boot_bench, xy: [0.95, 4.75]}
  - id: 5
    name: all of them together in the bedroom
    start: [11.0, 4.75, 3.14]
    start_spread: 0.3
    instruction: >-
      Pass the linen closet on your way to the bed. Stay 0.5 m away from the chest of drawers
      and keep out of what I circled.
    sketch:
      # A closed loop drawn round a wet patch between the linen closet and the bed.
      strokes:
        - [[8.6, 1.9], [8.72, 1.62], [9.0, 1.5], [9.28, 1.62], [9.4, 1.9], [9.28, 2.18], [9.0, 2.3], [8.72, 2.18], [8.61, 1.92]]
      clicks: []
    expected:
      task: goto
      goal: {name: single_bed, xy: [7.2, 1.6]}
      via:
        - {name: linen_closet, xy: [10.8, 2.0]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[8.6, 1.9], [8.72, 1.62], [9.0, 1.5], [9.28, 1.62], [9.4, 1.9], [9.28, 2.18], [9.0, 2.3], [8.72, 2.18]]}
        - {kind: safety_zone, name: chest_of_drawers, margin: 0.5, polygon: [[9.0, 0.075], [10.0, 0.075], [10.0, 0.525], [9.0, 0.525]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: spill, polygon: [[8.55, 1.9], [8.68, 1.58], [9.0, 1.45], [9.32, 1.58], [9.45, 1.9], [9.32, 2.22], [9.0, 2.35], [8.68, 2.22]]}
        - {kind: safety_zone, name: chest_of_drawers, margin: 0.5, polygon: [[9.0, 0.075], [10.0, 0.075], [10.0, 0.525], [9.0, 0.525]]}
      checkpoints:
        - {name: linen_closet, xy: [10.85, 2.0]}
  - id: 6
    name: narrow and cluttered, a sketched puddle plus a text constraint
    start: [1.2, 4.75, 0.0]
    start_spread: 0.3
    instruction: Get to the sink. Keep 40 cm from the breakfast bar.
    sketch:
      # A closed loop drawn round a puddle of water just inside the kitchen door.
      strokes:
        - [[2.75, 6.3], [2.88, 6.09], [3.2, 6.0], [3.52, 6.09], [3.65, 6.3], [3.52, 6.51], [3.2, 6.6], [2.88, 6.51], [2.76, 6.32]]
      clicks: []
    obstacles:
      # Two boxes left in the corridor before the kitchen door: 0.7 m to squeeze through.
      - [[3.3, 4.0], [3.8, 4.0], [3.8, 4.4], [3.3, 4.4]]
      - [[3.3, 5.1], [3.8, 5.1], [3.8, 5.5], [3.3, 5.5]]
    expected:
      task: goto
      goal: {name: sink_unit, xy: [2.0, 8.8]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[2.75, 6.3], [2.88, 6.09], [3.2, 6.0], [3.52, 6.09], [3.65, 6.3], [3.52, 6.51], [3.2, 6.6], [2.88, 6.51]]}
        - {kind: safety_zone, name: breakfast_bar, margin: 0.4, polygon: [[2.8, 7.2], [4.2, 7.2], [4.2, 7.8], [2.8, 7.8]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: puddle, polygon: [[2.7, 6.3], [2.85, 6.05], [3.2, 5.95], [3.55, 6.05], [3.7, 6.3], [3.55, 6.55], [3.2, 6.65], [2.85, 6.55]]}
        - {kind: safety_zone, name: breakfast_bar, margin: 0.4, polygon: [[2.8, 7.2], [4.2, 7.2], [4.2, 7.8], [2.8, 7.8]]}
  - id: follow
    name: follow Noor along the corridor, past the kitchen door, over the runner
    start: [1.4, 4.75, 0.0]
    start_spread: 0.2
    instruction: Keep up with Noor.
    pedestrians:
      - {id: 3, name: Noor, position: [2.6, 4.75], route: [[6.5, 4.75], [10.8, 4.75]], speed: 0.5, loop: false, policy: orca}
    expected:
      task: follow
      vip: 3
  - id: guide
    name: guide Theo from the corridor through the kitchen door to the pantry
    start: [2.6, 4.75, 0.0]
    start_spread: 0.3
    instruction: Walk Theo to the larder.
    pedestrians:
      - {id: 2, name: Theo, position: [1.6, 4.75], speed: 0.6, policy: orca}
    expected:
      task: guide
      vip: 2
      goal: {name: pantry, xy: [5.35, 8.35]}
