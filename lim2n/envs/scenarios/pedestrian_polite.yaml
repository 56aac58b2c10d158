# A variant of the Pedestrian Scenario with polite walkers: an ORCA walker keeps 0.3 m more
# off the robot than plain RVO2 would (pedestrians.orca_robot_margin), the benchmark's default
# before v2. Not in the default run: `python evaluate.py --scenario pedestrian_polite`.
name: pedestrian_polite
map: apartment
episodes: 50
walkers: scripted
env: [pedestrians.orca_robot_margin=0.3]
