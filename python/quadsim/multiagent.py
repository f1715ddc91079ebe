"""The PettingZoo ``ParallelEnv`` of quadsim: every vehicle of a scenario with ``[[vehicles]]``
is an agent, all flying in one rigid-body world, stepped in Rust with the GIL released.

Needs the ``multiagent`` extra (``pip install "quadsim[multiagent]"``: PettingZoo).

- Agents: the vehicle names, in the scenario's order (``possible_agents``). An agent leaves
  ``agents`` at the step it is terminated (its run ended early: crash, divergence; or it left
  the task's box) or truncated (the scenario's, or ``episode_s``'s, end); a crashed vehicle's
  motors are cut and it falls, and can still hit the others.
- Actions: per agent exactly as in the single-vehicle environments (``action=`` is
  ``"rotor_speeds"``, ``"wrench"`` or ``"thrust_rates"``, see :mod:`quadsim.envs`), a
  ``Box(-1, 1)`` of float32.
- Observation (float32, ``18 + 6 * (n - 1)``): the single-vehicle environment's 18 values
  (measured position and velocity error to the agent's own reference, the measured attitude as
  a rotation matrix body to world row-major, the gyro), then for each other vehicle in the
  scenario's order (skipping the agent itself) its true position and velocity relative to the
  agent's true state (m, 3; m/s, 3), zero once that vehicle has ended.
- Reward per agent and step: the task's (1 at its reference falling linearly to 0 at
  ``box_m``, minus 0.01 per rad/s of body rate), minus ``collision_penalty`` at a step in which
  the vehicle's contacts (with the ground, an obstacle or another vehicle) grew.
- Tasks: ``"hover"`` (hold each vehicle's own reference; a formation follower flies its
  leader's, moved by its offset) and ``"fault_recovery"`` (the same through a fault drawn per
  vehicle: a drawn rotor fault replaces the vehicle's own rotor faults, a sensor fault its
  sensor faults). Each reset draws every vehicle's start (within
  ``offset_m`` of its reference at t = 0, roll and pitch within ``tilt_rad``, rotors at hover
  speed) and its sensor seed, as ``vehicles[i].initial.*`` / ``vehicles[i].seed`` overrides;
  the same seed gives the same episode bit for bit.
- ``infos[agent]``: ``status``, ``reason``, ``time_s``, ``contacts``.
- Onboard cameras: an agent whose vehicle has ``[[vehicles.sensors.camera]]`` observes a
  ``spaces.Dict``: ``"state"`` (the vector above) and ``"cameras"`` (per camera its outputs:
  ``"rgb"`` uint8 (H, W, 3), ``"depth_m"`` float32 (H, W), ``"segmentation"`` uint16 (H, W)), as
  in :mod:`quadsim.envs`; its cameras see the other vehicles. Each reset opens the renderers
  anew (tens of milliseconds per camera vehicle on lavapipe).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from quadsim._quadsim import FleetEpisodes
from quadsim.envs import _camera_space, _overrides


class QuadsimParallelEnv(ParallelEnv):
    """Every vehicle of a ``[[vehicles]]`` scenario as an agent (see the module's documentation)."""

    metadata = {"render_modes": [], "name": "quadsim_parallel_v0", "is_parallelizable": True}

    def __init__(
        self,
        scenario: str | None = "formation_figure_eight",
        *,
        toml: str | None = None,
        task: str = "hover",
        action: str = "rotor_speeds",
        overrides=None,
        offset_m: float = 0.1,
        tilt_rad: float = 0.05,
        box_m: float = 2.0,
        episode_s: float | None = None,
        onset_s: tuple[float, float] = (1.0, 3.0),
        collision_penalty: float = 1.0,
        render_mode: str | None = None,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}: quadsim's ParallelEnv does not render")
        self.render_mode = None
        self._fleet = FleetEpisodes(
            task,
            None if toml is not None else (str(scenario) if scenario is not None else None),
            toml=toml,
            overrides=_overrides(None, None, overrides),
            action=action,
            offset_m=offset_m,
            tilt_rad=tilt_rad,
            box_m=box_m,
            episode_s=episode_s,
            onset_s=tuple(onset_s),
            collision_penalty=collision_penalty,
        )
        self.possible_agents: list[str] = list(self._fleet.names)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._act_lens = list(self._fleet.act_lens)
        self._offsets = np.concatenate([[0], np.cumsum(self._act_lens)]).astype(int)
        self._obs_len = self._fleet.obs_len
        state = spaces.Box(-np.inf, np.inf, (self._obs_len,), np.float32)
        self._cameras = {a: self._fleet.cameras(i) for a, i in self._index.items()}
        self._observation_spaces = {
            a: spaces.Dict({"state": state, "cameras": _camera_space(self._cameras[a])}) if self._cameras[a] else state
            for a in self.possible_agents
        }
        self._action_spaces = {
            a: spaces.Box(-1.0, 1.0, (n,), np.float32) for a, n in zip(self.possible_agents, self._act_lens)
        }
        self.agents: list[str] = list(self.possible_agents)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[self._agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        return self._action_spaces[self._agent(agent)]

    def _agent(self, agent) -> str:
        if agent not in self._index:
            raise ValueError(f"unknown agent {agent!r} (agents: {', '.join(self.possible_agents)})")
        return agent

    def _split(self, flat: np.ndarray, agents) -> dict[str, Any]:
        rows = flat.reshape(len(self.possible_agents), self._obs_len)
        out: dict[str, Any] = {}
        for a in agents:
            i = self._index[a]
            row = rows[i].copy()
            out[a] = {"state": row, "cameras": self._fleet.camera_observations(i)} if self._cameras[a] else row
        return out

    def _info(self, agent: str) -> dict[str, Any]:
        status, reason, t, contacts = self._fleet.episode_status(self._index[agent])
        return {"status": status, "reason": reason, "time_s": t, "contacts": contacts}

    def reset(self, seed: int | None = None, options: dict | None = None):
        # No options are read (PettingZoo's API test passes some).
        obs = self._fleet.reset(seed)
        self.agents = list(self.possible_agents)
        return self._split(obs, self.agents), {a: self._info(a) for a in self.agents}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("every agent has ended: call reset()")
        flat = np.zeros(int(self._offsets[-1]), dtype=np.float32)
        for agent, action in actions.items():
            self._agent(agent)
            i = self._index[agent]
            if agent not in self.agents:
                continue  # an agent that has ended: its action is ignored
            a = np.asarray(action, dtype=np.float32).reshape(-1)
            if a.shape != (self._act_lens[i],):
                raise ValueError(f"actions[{agent!r}]: expected {self._act_lens[i]} values, got shape {np.shape(action)}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"actions[{agent!r}] = {a.tolist()}: actions must be finite (not NaN or inf)")
            flat[self._offsets[i] : self._offsets[i + 1]] = a
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: missing for agent(s) {', '.join(map(repr, missing))}")
        flew = list(self.agents)
        obs, rewards, terminated, truncated = self._fleet.step(flat)
        i = self._index
        observations = self._split(obs, flew)
        out_rewards = {a: float(rewards[i[a]]) for a in flew}
        terminations = {a: bool(terminated[i[a]]) for a in flew}
        truncations = {a: bool(truncated[i[a]]) for a in flew}
        infos = {a: self._info(a) for a in flew}
        self.agents = [a for a in flew if not (terminations[a] or truncations[a])]
        return observations, out_rewards, terminations, truncations, infos

    def render(self) -> None:
        return None

    def close(self) -> None:
        pass

    def state(self) -> np.ndarray:
        """Every agent's observation, one row each (ended agents' rows as they last were)."""
        return self._fleet.observations().reshape(len(self.possible_agents), self._obs_len)


def parallel_env(**kw) -> QuadsimParallelEnv:
    """A :class:`QuadsimParallelEnv` (PettingZoo's conventional constructor name)."""
    return QuadsimParallelEnv(**kw)
