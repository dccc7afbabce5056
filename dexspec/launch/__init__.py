"""Launching: the Hydra app behind `dexspec run` (single runs and multirun sweeps) and the task factory."""
