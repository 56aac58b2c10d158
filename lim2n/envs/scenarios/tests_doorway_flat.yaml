# The benchmark tests of the held-out "doorway_flat" map (a living room, x 0..6, and a
# bedroom, x 6..12, joined by one 0.9 m door at x = 6, y 3.55..4.45): the paper's six kinds
# (difficulty rising from 1 to 6), a following and a guiding test, and the map's three
# walkers. The schema is that of tests.yaml (see its header).
map: doorway_flat
# Who crosses the robot's way in scenarios with `walkers: scripted`: one walking up and down
# the living room in front of the door, one up and down the bedroom just past the door (ORCA),
# one back and forth between the bed and the dresser.
walkers:
  - {id: 10, position: [4.8, 6.9], route: [[4.8, 1.0], [4.8, 6.9]], speed: 0.7}
  - {id: 11, position: [7.4, 1.5], route: [[7.4, 6.6], [7.4, 1.5]], speed: 0.6, policy: orca}
  - {id: 12, position: [10.8, 2.2], route: [[8.4, 2.2], [10.8, 2.2]], speed: 0.5}
tests:
  - id: 1
    name: plain point-to-point, through the door
    start: [2.6, 2.2, 0.3]
    instruction: Drive over to the wardrobe.
    expected:
      task: goto
      goal: {name: wardrobe, xy: [8.5, 6.75]}
  - id: 2
    name: the rug on the direct path to the door
    start: [0.8, 3.8, 0.0]
    instruction: Make your way to the bed without crossing the rug.
    expected:
      task: goto
      goal: {name: double_bed, xy: [9.35, 4.0]}
      constraints:
        - {kind: potential_obstacle, name: floor_rug, margin: 0.0, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: floor_rug, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
  - id: 3
    name: safety zone round the bed, passed on its way to the dresser
    start: [8.6, 6.5, -1.57]
    instruction: Head to the chest of drawers, keeping half a metre from the bed.
    expected:
      task: goto
      goal: {name: dresser, xy: [10.8, 1.0]}
      constraints:
        - {kind: safety_zone, name: double_bed, margin: 0.5, polygon: [[9.9, 3.2], [11.9, 3.2], [11.9, 4.8], [9.9, 4.8]]}
    truth:
      hazards:
        - {kind: safety_zone, name: double_bed, margin: 0.5, polygon: [[9.9, 3.2], [11.9, 3.2], [11.9, 4.8], [9.9, 4.8]]}
  - id: 4
    name: a route that must pass by the coffee table
    start: [10.5, 6.3, 3.14]
    instruction: Take me to the tv bench, and pass the coffee table on the way.
    expected:
      task: goto
      goal: {name: media_console, xy: [2.5, 1.1]}
      via:
        - {name: coffee_table, xy: [3.55, 5.8]}
    truth:
      checkpoints:
        - {name: coffee_table, xy: [3.45, 5.8]}
  - id: 5
    name: all of them together
    start: [9.2, 5.6, 3.14]
    instruction: >-
      Stop by the shoe shelf, then head for the two-seater. Keep off the rug and 0.5 m from the
      coffee table.
    expected:
      task: goto
      goal: {name: loveseat, xy: [3.95, 7.25]}
      via:
        - {name: shoe_rack, xy: [1.35, 1.1]}
      constraints:
        - {kind: potential_obstacle, name: floor_rug, margin: 0.0, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
        - {kind: safety_zone, name: coffee_table, margin: 0.5, polygon: [[2.0, 5.5], [3.0, 5.5], [3.0, 6.1], [2.0, 6.1]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: floor_rug, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
        - {kind: safety_zone, name: coffee_table, margin: 0.5, polygon: [[2.0, 5.5], [3.0, 5.5], [3.0, 6.1], [2.0, 6.1]]}
      checkpoints:
        - {name: shoe_rack, xy: [1.2, 1.0]}
  - id: 6
    name: narrow and cluttered, a sketched puddle plus text constraints
    start: [0.9, 5.6, -0.2]
    instruction: Over to the desk, please. Don't walk on the runner, and give the low table 40 cm.
    sketch:
      # A closed loop drawn round a spilt flower vase on the bedroom floor, past the door.
      strokes:
        - [[7.05, 2.6], [7.15, 2.3], [7.5, 2.25], [7.85, 2.3], [7.95, 2.6], [7.85, 2.9], [7.5, 2.95], [7.15, 2.9], [7.07, 2.62]]
      clicks: []
    obstacles:
      # Two boxes just inside the bedroom door, left 0.7 m apart: the way squeezes between them
      # (neither can be passed on its wall side).
      - [[6.3, 2.95], [6.8, 2.95], [6.8, 3.65], [6.3, 3.65]]
      - [[6.3, 4.35], [6.8, 4.35], [6.8, 5.05], [6.3, 5.05]]
    expected:
      task: goto
      goal: {name: writing_desk, xy: [8.0, 1.3]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[7.05, 2.6], [7.15, 2.3], [7.5, 2.25], [7.85, 2.3], [7.95, 2.6], [7.85, 2.9], [7.5, 2.95], [7.15, 2.9]]}
        - {kind: potential_obstacle, name: floor_rug, margin: 0.0, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
        - {kind: safety_zone, name: coffee_table, margin: 0.4, polygon: [[2.0, 5.5], [3.0, 5.5], [3.0, 6.1], [2.0, 6.1]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: puddle, polygon: [[7.0, 2.6], [7.1, 2.25], [7.5, 2.2], [7.9, 2.25], [8.0, 2.6], [7.9, 2.95], [7.5, 3.0], [7.1, 2.95]]}
        - {kind: potential_obstacle, name: floor_rug, polygon: [[1.5, 3.05], [3.5, 3.05], [3.5, 4.55], [1.5, 4.55]]}
        - {kind: safety_zone, name: coffee_table, margin: 0.4, polygon: [[2.0, 5.5], [3.0, 5.5], [3.0, 6.1], [2.0, 6.1]]}
  - id: follow
    name: follow Sam across the living room and through the door
    start: [1.7, 4.0, 0.0]
    start_spread: 0.2
    instruction: Please follow Sam wherever he goes.
    pedestrians:
      # ORCA: the SFM walker stalls about 0.8 m short of any wall here and so never passes
      # the 0.9 m door.
      - {id: 1, name: Sam, position: [2.6, 4.0], route: [[6.0, 4.0], [8.3, 4.0], [8.8, 6.2]], speed: 0.5, loop: false, policy: orca}
    expected:
      task: follow
      vip: 1
  - id: guide
    name: guide Jordan through the door to the nightstand
    start: [3.5, 1.6, 2.4]
    instruction: Show Jordan the way to the bedside table.
    pedestrians:
      # ORCA, as Sam in the following test: an SFM VIP cannot get through the door.
      - {id: 2, name: Jordan, position: [2.2, 2.5], speed: 0.6, policy: orca}
    expected:
      task: guide
      vip: 2
      goal: {name: nightstand, xy: [10.8, 5.45]}
