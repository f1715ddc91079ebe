"""quadsim: a 3D simulator for testing fault-tolerant quadrotor control, from Python.

- ``quadsim.Simulation``: one world (a scenario file, a built-in name or TOML text, with
  ``--set``-style overrides) stepped by commands or flown by a controller.
- ``quadsim.Controller``: a registered controller (``sim.controller("proposed")``).
- ``quadsim.scenarios()`` / ``quadsim.controllers()``: the built-in names.
- ``quadsim.held_wrench(...)``: the rigid plant's body wrench at given rotor speeds, body rates
  and airspeed (what ``benches/rotorpy/check.py`` compares with RotorPy).
- Gymnasium environments, registered on import: ``quadsim/Hover-v0``,
  ``quadsim/Waypoints-v0``, ``quadsim/FaultRecovery-v0`` (see ``quadsim.envs``).

Units are SI and angles radians throughout.
"""

from quadsim._quadsim import Controller, Simulation, Worlds, __version__, controllers, held_wrench, scenarios

__all__ = ["Controller", "Simulation", "Worlds", "__version__", "controllers", "envs", "held_wrench", "scenarios"]

from quadsim import envs as envs  # noqa: E402

envs.register()
