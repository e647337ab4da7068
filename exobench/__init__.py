"""exobench: visual offline RL under exogenous information.

>>> import exobench
>>> env = exobench.make("cheetah-run", "background-video-episode", size=84, seed=0)
>>> obs, info = env.reset()
"""

from exobench._version import __version__
from exobench.envs import ExoEnv, make

__all__ = ["ExoEnv", "__version__", "make"]
