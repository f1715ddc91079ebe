"""quadsim: a 3D simulator for testing fault-tolerant quadrotor control, from Python.

- ``quadsim.Simulation``: one world (a scenario file, a built-in name or TOML text, with
  ``--set``-style overrides) stepped by commands or flown by a controller.
- ``quadsim.Controller``: a registered controller (``sim.controller("proposed")``).
- ``quadsim.scenarios()`` / ``quadsim.controllers()``: the built-in names.
- ``quadsim.held_wrench(...)``: the rigid plant's body wrench at given rotor speeds, body rates
  and airspeed (what ``benches/rotorpy/check.py`` compares with RotorPy).
- Gymnasium environments, registered on import: ``quadsim/Hover-v0``,
  ``quadsim/Waypoints-v0``, ``quadsim/FaultRecovery-v0`` (see ``quadsim.envs``).
- ``quadsim.QuadsimParallelEnv``: the PettingZoo ``ParallelEnv`` whose agents are the vehicles
  of a scenario with ``[[vehicles]]`` in one world (see ``quadsim.multiagent``; needs the
  ``multiagent`` extra, PettingZoo, and is imported on first use).

Units are SI and angles radians throughout.
"""

from quadsim._quadsim import (
    Controller,
    FleetEpisodes,
    Simulation,
    Worlds,
    __version__,
    controllers,
    held_wrench,
    scenarios,
)

__all__ = [
    "Controller",
    "FleetEpisodes",
    "QuadsimParallelEnv",
    "Simulation",
    "Worlds",
    "__version__",
    "controllers",
    "envs",
    "held_wrench",
    "multiagent",
    "scenarios",
]


def __getattr__(name: str):
    # PettingZoo is an optional extra: the multi-agent module is imported when first asked for.
    if name in ("QuadsimParallelEnv", "multiagent"):
        import importlib

        try:
            multiagent = importlib.import_module("quadsim.multiagent")
        except ModuleNotFoundError as e:
            if e.name != "pettingzoo":
                raise
            raise ImportError(
                f"quadsim.{name} needs PettingZoo: pip install \"quadsim[multiagent]\"", name=name
            ) from e
        return multiagent if name == "multiagent" else multiagent.QuadsimParallelEnv
    raise AttributeError(f"module 'quadsim' has no attribute {name!r}")


from quadsim import envs as envs  # noqa: E402

envs.register()
