"""Real-robot bridges (issue 9): ROS 2 node, recorded-bag replay, Mecanum kinematics.

Not built yet: this package holds no code until the real-robot issue lands.
"""
