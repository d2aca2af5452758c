"""LeRobot environments: the simulated tasks behind ``--env.type=dexteleop`` (gymnasium)."""

from dexteleop.envs.config_dexteleop_env import DexTeleopEnvConfig, register_gym_envs
from dexteleop.envs.dexteleop_env import DexTeleopEnv

register_gym_envs()

__all__ = ["DexTeleopEnv", "DexTeleopEnvConfig", "register_gym_envs"]
