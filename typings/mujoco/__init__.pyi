# mujoco's bindings (MjModel, MjData, mj_*, mjt* enums) live in compiled pybind11 modules with no .pyi, imported
# with `from mujoco._structs import *`: pyright sees none of their names. This stub says so: every name is Any.
# Submodules written in Python (mujoco.rollout, mujoco.batch) still resolve to the installed package.
from typing import Any

def __getattr__(name: str) -> Any: ...
