# The paper's Pedestrian Scenario: the same tests with the map's walkers (on the apartment the
# paper's three people walking back and forth across the robot's way). Each seed varies their
# starts, routes, speeds and policies. They are plain RVO2 / SFM walkers: an ORCA walker sees
# the robot as it is (no extra margin), leaves half of every avoidance to it, and the robot
# does not reciprocate. `--env pedestrians.count=N` adds random walkers up to N in all.
name: pedestrian
map: apartment
episodes: 50
walkers: scripted
env: [pedestrians.orca_robot_margin=0]
