"""lim2n: language- and sketch-driven multitask robot navigation (LIM2N), made real.

``import lim2n`` registers the Gymnasium environments and imports nothing heavy (no torch,
no numba): ``gym.make("lim2n/Nav-v0")`` loads the env modules when it is called.
"""

from gymnasium.envs.registration import register, registry

from lim2n.errors import InputError, OptionError

__version__ = "0.1.0"

if "lim2n/Nav-v0" not in registry:
    register(id="lim2n/Nav-v0", entry_point="lim2n.envs.nav_env:NavEnv")
if "lim2n/Benchmark-v0" not in registry:
    register(id="lim2n/Benchmark-v0", entry_point="lim2n.envs.scenarios:BenchmarkEnv")

__all__ = ["InputError", "OptionError", "__version__"]
