"""Real-robot bridges: the policy's observation from real data, the control loop with its
safety stop, a ROS 2 node and recorded-bag replay.

The pure-Python parts are imported here; :mod:`lim2n.hw.ros_node` (needs a ROS 2 install)
and :mod:`lim2n.hw.replay` (needs ``pip install 'lim2n[hw]'``) are imported on use.
"""

from lim2n.hw.controller import BridgeController, Command, ControllerConfig, controller_for
from lim2n.hw.messages import Odometry, Persons
from lim2n.hw.observation import (
    BridgeError,
    LaserScanData,
    NavEnvAdapter,
    NonFiniteInput,
    NotReady,
    ScanResampler,
)
from lim2n.hw.safety import SafetyStop

__all__ = [
    "BridgeController",
    "BridgeError",
    "Command",
    "ControllerConfig",
    "LaserScanData",
    "NavEnvAdapter",
    "NonFiniteInput",
    "NotReady",
    "Odometry",
    "Persons",
    "SafetyStop",
    "ScanResampler",
    "controller_for",
]
