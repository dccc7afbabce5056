"""dexspec: dexterous-manipulation RL experiments as validated YAML specs."""

__version__ = "0.1.0"
