# The paper's six benchmark tests (difficulty rising from 1 to 6), plus a following and a
# guiding test, on the built-in "apartment" map (a living room with a kitchen corner), and
# the paper's three walkers of its Pedestrian Scenario.
# Each test holds:
#   start        robot pose [x, y, theta] (m, m, rad); each seed draws the start from the disc
#                of radius start_spread (0.4 m) round it, or from start_region (a polygon),
#                and the heading from theta ± heading_spread (0.4 rad)
#   instruction  what the user says
#   sketch       what the user draws: strokes (lists of [x, y]) and clicks, map metres
#   expected     the plan the language and sketch layers should produce (lim2n parse shape);
#                it is what the robot is told when no parser runs
#   truth        what is really on the floor: hazards scored as alpha/beta, checkpoints as gamma
#   pedestrians  test-specific people (the VIP); a scenario may add the walkers below
#   obstacles    extra laser-visible clutter (polygons)
map: apartment
# Who crosses the robot's way in scenarios with `walkers: scripted` (the paper's three people
# walking back and forth: one ORCA, two Social Force Model). Each seed moves their starts and
# route points a little, scales their speeds and draws each one's policy.
walkers:
  - {id: 10, position: [1.0, 5.3], route: [[5.4, 5.3], [1.0, 5.3]], speed: 0.7}
  - {id: 11, position: [5.6, 4.8], route: [[5.6, 1.2], [5.6, 4.8]], speed: 0.6, policy: orca}
  - {id: 12, position: [8.6, 5.0], route: [[8.6, 1.0], [8.6, 5.0]], speed: 0.5}
tests:
  - id: 1
    name: plain point-to-point
    start: [4.5, 2.0, 1.57]
    instruction: Go to the fridge.
    expected:
      task: goto
      goal: {name: fridge, xy: [9.35, 6.45]}
  - id: 2
    name: carpet on the direct path
    start: [0.9, 4.2, 0.0]
    instruction: Go to the box, and don't step on the carpet.
    expected:
      task: goto
      goal: {name: box, xy: [6.35, 3.8]}
      constraints:
        - {kind: potential_obstacle, name: carpet, margin: 0.0, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: carpet, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
  - id: 3
    name: safety zone around the glass cabinet on the way
    start: [9.1, 0.8, 1.57]
    instruction: Go to the fridge and keep half a metre away from the glass cabinet.
    expected:
      task: goto
      goal: {name: fridge, xy: [9.35, 6.45]}
      constraints:
        - {kind: safety_zone, name: glass_cabinet, margin: 0.5, polygon: [[9.47, 2.0], [9.97, 2.0], [9.97, 3.2], [9.47, 3.2]]}
    truth:
      hazards:
        - {kind: safety_zone, name: glass_cabinet, margin: 0.5, polygon: [[9.47, 2.0], [9.97, 2.0], [9.97, 3.2], [9.47, 3.2]]}
  - id: 4
    name: a route that must pass by the bookshelf
    start: [4.5, 2.0, 3.14]
    instruction: Go to the sofa, passing by the bookshelf.
    expected:
      task: goto
      goal: {name: sofa, xy: [1.3, 6.0]}
      via:
        - {name: bookshelf, xy: [0.97, 3.6]}
    truth:
      checkpoints:
        - {name: bookshelf, xy: [0.9, 3.6]}
  - id: 5
    name: all of them together
    start: [8.3, 3.3, 3.14]
    instruction: >-
      Go to the sofa by way of the bookshelf. Don't walk on the carpet, and keep 0.5 m away
      from the box.
    expected:
      task: goto
      goal: {name: sofa, xy: [1.3, 6.0]}
      via:
        - {name: bookshelf, xy: [0.97, 3.6]}
      constraints:
        - {kind: potential_obstacle, name: carpet, margin: 0.0, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
        - {kind: safety_zone, name: box, margin: 0.5, polygon: [[6.9, 3.5], [7.5, 3.5], [7.5, 4.1], [6.9, 4.1]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: carpet, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
        - {kind: safety_zone, name: box, margin: 0.5, polygon: [[6.9, 3.5], [7.5, 3.5], [7.5, 4.1], [6.9, 4.1]]}
      checkpoints:
        - {name: bookshelf, xy: [0.9, 3.6]}
  - id: 6
    name: narrow and cluttered, a sketched puddle plus text constraints
    start: [8.8, 6.6, 3.14]
    instruction: Go to the armchair. Stay off the carpet and keep 40 cm from the dining table.
    sketch:
      # A closed loop drawn around a puddle of milk in front of the TV.
      strokes:
        - [[5.1, 3.7], [5.5, 3.6], [5.9, 3.7], [6.0, 4.0], [5.9, 4.3], [5.5, 4.4], [5.1, 4.3], [5.0, 4.0], [5.12, 3.72]]
      clicks: []
    obstacles:
      # Two boxes left in the kitchen doorway: 0.7 m to squeeze through.
      - [[6.3, 4.75], [6.8, 4.75], [6.8, 5.25], [6.3, 5.25]]
      - [[7.5, 4.75], [8.0, 4.75], [8.0, 5.25], [7.5, 5.25]]
    expected:
      task: goto
      goal: {name: armchair, xy: [3.28, 1.57]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[5.1, 3.7], [5.5, 3.6], [5.9, 3.7], [6.0, 4.0], [5.9, 4.3], [5.5, 4.4], [5.1, 4.3], [5.0, 4.0]]}
        - {kind: potential_obstacle, name: carpet, margin: 0.0, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
        - {kind: safety_zone, name: dining_table, margin: 0.4, polygon: [[3.3, 5.85], [4.7, 5.85], [4.7, 6.75], [3.3, 6.75]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: puddle, polygon: [[5.05, 3.65], [5.5, 3.55], [5.95, 3.65], [6.05, 4.0], [5.95, 4.35], [5.5, 4.45], [5.05, 4.35], [4.95, 4.0]]}
        - {kind: potential_obstacle, name: carpet, polygon: [[1.6, 3.5], [3.6, 3.5], [3.6, 4.9], [1.6, 4.9]]}
        - {kind: safety_zone, name: dining_table, margin: 0.4, polygon: [[3.3, 5.85], [4.7, 5.85], [4.7, 6.75], [3.3, 6.75]]}
  - id: follow
    name: follow Robin along the room
    start: [0.9, 2.2, 0.0]
    instruction: Follow Robin.
    pedestrians:
      - {id: 1, name: Robin, position: [2.1, 2.2], route: [[5.5, 2.4], [6.2, 4.9]], speed: 0.5, loop: false}
    expected:
      task: follow
      vip: 1
  - id: guide
    name: guide Alex to the fridge
    start: [5.5, 1.5, 1.57]
    instruction: Guide Alex to the fridge.
    pedestrians:
      - {id: 2, name: Alex, position: [4.0, 2.8], speed: 0.6}
    expected:
      task: guide
      vip: 2
      goal: {name: fridge, xy: [9.35, 6.45]}
