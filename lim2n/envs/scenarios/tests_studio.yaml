# The six benchmark tests (difficulty rising from 1 to 6), plus a following and a guiding
# test, on the held-out "studio" map (one open 10 x 8 m room: a lounge, a sleeping nook, a
# kitchenette and a work corner, with a free-standing room divider between the lounge and the
# work corner and a yoga mat, invisible to the laser, on the floor of the work corner), and
# three walkers for the Pedestrian Scenario. Same schema as tests.yaml (see its header):
#   start        robot pose [x, y, theta]; each seed draws the start from the disc of radius
#                start_spread (0.4 m) round it and the heading from theta ± heading_spread
#   instruction  what the user says; sketch what the user draws (map metres)
#   expected     the plan the language and sketch layers should produce (lim2n parse shape)
#   truth        what is really on the floor: hazards scored as alpha/beta, checkpoints as gamma
#   pedestrians  test-specific people (the VIP); obstacles extra laser-visible clutter
map: studio
# Who crosses the robot's way in scenarios with `walkers: scripted`: one walks north-south
# between the potted plant and the bistro table (across the way into the kitchenette), one
# east-west across the lounge, and one north-south in the work corner (across the way under
# the room divider). Each seed moves their points a little, scales their speeds and draws
# each one's policy. Their turning points stand 0.5 m or more off furniture: the SFM walkers
# stall in gaps of about 1.1 m, such as the one between the room divider and the plant.
walkers:
  - {id: 10, position: [6.3, 6.6], route: [[6.5, 4.5], [6.3, 6.6]], speed: 0.6}
  - {id: 11, position: [1.6, 4.4], route: [[4.0, 4.5], [1.6, 4.4]], speed: 0.5, policy: orca}
  - {id: 12, position: [7.0, 1.0], route: [[7.0, 2.6], [7.0, 1.0]], speed: 0.5}
tests:
  - id: 1
    name: from the sleeping nook round the room divider to the desk
    start: [1.0, 5.6, -0.6]
    instruction: Drive over to the computer desk.
    expected:
      task: goto
      goal: {name: work_desk, xy: [8.5, 1.2]}
  - id: 2
    name: yoga mat on the direct path to the coat rack
    start: [8.9, 2.2, 2.0]
    start_spread: 0.3
    instruction: Make your way to the coat rack without stepping on the exercise mat.
    expected:
      task: goto
      goal: {name: coat_rack, xy: [8.95, 4.0]}
      constraints:
        - {kind: potential_obstacle, name: yoga_mat, margin: 0.0, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: yoga_mat, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
  - id: 3
    name: safety zone around the potted plant on the way from the lounge to the fridge
    start: [2.8, 3.0, 0.5]
    instruction: Head for the fridge, keeping half a metre away from the potted plant.
    expected:
      task: goto
      goal: {name: mini_fridge, xy: [8.85, 6.2]}
      constraints:
        - {kind: safety_zone, name: potted_plant, margin: 0.5, polygon: [[4.75, 4.75], [5.25, 4.75], [5.25, 5.25], [4.75, 5.25]]}
    truth:
      hazards:
        - {kind: safety_zone, name: potted_plant, margin: 0.5, polygon: [[4.75, 4.75], [5.25, 4.75], [5.25, 5.25], [4.75, 5.25]]}
  - id: 4
    name: a detour that must pass by the ottoman
    start: [4.2, 3.2, 2.36]
    instruction: Swing by the ottoman on your way to the daybed.
    expected:
      task: goto
      goal: {name: daybed, xy: [1.05, 6.4]}
      via:
        - {name: ottoman, xy: [2.25, 2.1]}
    truth:
      checkpoints:
        - {name: ottoman, xy: [2.2, 2.1]}
  - id: 5
    name: all of them together
    start: [9.0, 5.0, -1.57]
    instruction: >-
      Stop at the work desk first, then go to the sofa. Keep off the yoga mat and stay 50 cm
      away from the beanbag.
    expected:
      task: goto
      goal: {name: sectional_sofa, xy: [2.3, 1.5]}
      via:
        - {name: work_desk, xy: [8.5, 1.2]}
      constraints:
        - {kind: potential_obstacle, name: yoga_mat, margin: 0.0, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
        - {kind: safety_zone, name: bean_bag, margin: 0.5, polygon: [[3.25, 1.65], [3.95, 1.65], [3.95, 2.35], [3.25, 2.35]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: yoga_mat, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
        - {kind: safety_zone, name: bean_bag, margin: 0.5, polygon: [[3.25, 1.65], [3.95, 1.65], [3.95, 2.35], [3.25, 2.35]]}
      checkpoints:
        - {name: work_desk, xy: [8.5, 1.15]}
  - id: 6
    name: narrow and cluttered, a sketched puddle plus text constraints
    start: [8.5, 1.3, 2.1]
    start_spread: 0.3
    instruction: >-
      Please get to the mini fridge. Keep 40 cm clear of the bistro table and don't walk on
      the exercise mat.
    sketch:
      # A closed loop drawn round a long puddle (a spilt watering can) between the desk and
      # the yoga mat.
      strokes:
        - [[7.4, 2.1], [8.0, 2.0], [8.6, 2.1], [8.75, 2.3], [8.6, 2.5], [8.0, 2.6], [7.4, 2.5], [7.25, 2.3], [7.42, 2.12]]
      clicks: []
    obstacles:
      # Two boxes, one against the room divider and one on the west end of the yoga mat: 0.7 m
      # to squeeze through (or the long way round the divider).
      - [[6.2, 2.95], [6.65, 2.95], [6.65, 3.45], [6.2, 3.45]]
      - [[7.35, 2.95], [7.8, 2.95], [7.8, 3.45], [7.35, 3.45]]
    expected:
      task: goto
      goal: {name: mini_fridge, xy: [8.85, 6.2]}
      constraints:
        - {kind: potential_obstacle, name: sketch_1, margin: 0.0, polygon: [[7.4, 2.1], [8.0, 2.0], [8.6, 2.1], [8.75, 2.3], [8.6, 2.5], [8.0, 2.6], [7.4, 2.5], [7.25, 2.3]]}
        - {kind: safety_zone, name: bistro_table, margin: 0.4, polygon: [[7.2, 5.6], [8.0, 5.6], [8.0, 6.4], [7.2, 6.4]]}
        - {kind: potential_obstacle, name: yoga_mat, margin: 0.0, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
    truth:
      hazards:
        - {kind: potential_obstacle, name: puddle, polygon: [[7.37, 2.05], [8.0, 1.95], [8.63, 2.05], [8.8, 2.3], [8.63, 2.55], [8.0, 2.65], [7.37, 2.55], [7.2, 2.3]]}
        - {kind: safety_zone, name: bistro_table, margin: 0.4, polygon: [[7.2, 5.6], [8.0, 5.6], [8.0, 6.4], [7.2, 6.4]]}
        - {kind: potential_obstacle, name: yoga_mat, polygon: [[7.6, 2.9], [9.4, 2.9], [9.4, 3.5], [7.6, 3.5]]}
  - id: follow
    name: follow Ines from the lounge under the room divider and across the work corner
    start: [3.2, 3.1, 0.1]
    instruction: Please follow Ines.
    pedestrians:
      - {id: 1, name: Ines, position: [4.4, 3.3], route: [[5.2, 1.3], [7.6, 1.6], [7.8, 4.4]], speed: 0.5, loop: false}
    expected:
      task: follow
      vip: 1
  - id: guide
    name: guide Kai from the lounge round the end of the room divider to the filing cabinet
    start: [4.6, 2.8, 3.14]
    instruction: Show Kai the way to the file cabinet.
    pedestrians:
      - {id: 2, name: Kai, position: [3.4, 3.2], speed: 0.6}
    expected:
      task: guide
      vip: 2
      goal: {name: filing_cabinet, xy: [8.9, 1.8]}
