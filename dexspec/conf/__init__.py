"""Packaged Hydra configs (on every `dexspec run` search path): launcher presets under hydra/launcher/."""
