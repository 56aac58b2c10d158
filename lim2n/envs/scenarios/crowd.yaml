# The Crowd Scenario: the map's walkers plus random ones up to 8 people in all, half of the
# random ones plain RVO2 (ORCA with no extra margin round the robot), half SFM. Nobody gives
# way more than their model makes them. `--env pedestrians.count=N` changes the head count.
# A random walker starts at least 2 m from the robot's start (training's 1.5 m would put a
# walker that does not yield within reach in the first second in a small room).
name: crowd
map: apartment
episodes: 50
walkers: scripted
count: 8
orca_fraction: 0.5
env: [pedestrians.orca_robot_margin=0, pedestrians.spawn_distance=2.0]
