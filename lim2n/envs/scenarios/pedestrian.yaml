# The paper's Pedestrian Scenario: the same tests with three people walking back and forth
# across the robot's way (one ORCA, two Social Force Model).
name: pedestrian
map: apartment
tests: tests.yaml
episodes: 10
pedestrians:
  - {id: 10, position: [1.0, 5.3], route: [[5.4, 5.3], [1.0, 5.3]], speed: 0.7}
  - {id: 11, position: [5.6, 4.8], route: [[5.6, 1.2], [5.6, 4.8]], speed: 0.6, policy: orca}
  - {id: 12, position: [8.6, 5.0], route: [[8.6, 1.0], [8.6, 5.0]], speed: 0.5}
