"""Gymnasium environments of quadsim, stepped in Rust.

Registered on ``import quadsim``:

- ``quadsim/Hover-v0``: reach and hold the scenario's setpoint from a random start offset
  (``offset_m`` per axis, ``tilt_rad`` roll and pitch); 5 s episodes.
- ``quadsim/Waypoints-v0``: follow the ``waypoints`` scenario's minimum-snap slalom between
  pillars; a collision with anything ends the episode.
- ``quadsim/FaultRecovery-v0``: hold the setpoint through a rotor loss of effectiveness
  (20 to 50 %, a random rotor) or a gyro step bias (0.05 to 0.3 rad/s on p, q or r), either at
  a random onset in ``onset_s``; 6 s episodes.

Every environment takes ``scenario=`` (a file or built-in name), ``airframe=`` (a URDF),
``plant=`` (``"rigid"``, the default: rapier with the ground and obstacles; ``"fast"``: the same
force model without rapier or contacts, several times faster, for the tasks without obstacles),
``overrides=`` (more ``--set``-style overrides) and ``action=``:

- ``"rotor_speeds"`` (default): one number per rotor in [-1, 1]; 0 is the speed at which equal
  rotors carry the weight, +1 a rotor's top speed, -1 its lowest.
- ``"wrench"``: [U1, U2, U3, U4] in [-1, 1]; U1 0 is the weight, +1 ``u1_max``, -1 ``u1_min``;
  the torques are fractions of the airframe's torque limits.
- ``"thrust_rates"``: [U1, p, q, r]; U1 as for ``"wrench"``, body rates as fractions of pi rad/s,
  tracked by a proportional rate loop whose gain derives from the motor time constant.

Observation (float32, 18): measured position error to the setpoint (m, 3), measured velocity
error (m/s, 3), the measured attitude as a rotation matrix body to world (row-major, 9), the
gyro (rad/s, 3). Reward per control step: 1 at the setpoint falling linearly to 0 at ``box_m``
(true distance), minus 0.01 per rad/s of true body rate. An episode terminates on a crash,
collision, divergence or leaving the box (``box_m`` from the setpoint), and is truncated when
its time is up. ``info`` holds ``status``, ``reason`` and ``time_s``.

With onboard cameras (a scenario with ``[[sensors.camera]]``, e.g. ``scenario="camera_obstacles"``)
the observation is a ``spaces.Dict``: ``"state"`` (the 18 numbers above) and ``"cameras"``, per
camera name a Dict of its outputs: ``"rgb"`` uint8 (H, W, 3), ``"depth_m"`` float32 (H, W), m
along the optical axis (+inf where nothing is within its far distance), ``"segmentation"`` uint16
(H, W) labels (0 sky, 1 ground, 2.. the obstacles in scenario order). Each is the camera's latest
frame (it renders at its ``rate_hz`` on the software adapter; Mesa's lavapipe must be installed).

The vector environments (``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``) step all N worlds in Rust threads with the GIL
released and reset finished worlds at the next step (Gymnasium's ``NEXT_STEP`` autoreset).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadsim._quadsim import Worlds

OBS_LEN = 18

#: The observation space of each camera output: (dtype, low, high, extra dimensions).
_CAMERA_OUTPUTS = {
    "rgb": (np.uint8, 0, 255, (3,)),
    "depth_m": (np.float32, 0.0, np.inf, ()),
    "segmentation": (np.uint16, 0, np.iinfo(np.uint16).max, ()),
}


def _camera_space(cameras) -> spaces.Dict:
    """The space of the images of ``cameras`` ((name, width, height, outputs) each)."""
    per_camera = {}
    for name, width, height, outputs in cameras:
        images = {}
        for o in outputs:
            dtype, low, high, extra = _CAMERA_OUTPUTS[o]
            images[o] = spaces.Box(low, high, (height, width) + extra, dtype)
        per_camera[name] = spaces.Dict(images)
    return spaces.Dict(per_camera)


def _observation_space(worlds: Worlds) -> spaces.Space:
    """The space of one world's observation: the state vector, with the cameras' images when
    the scenario has cameras."""
    state = spaces.Box(-np.inf, np.inf, (OBS_LEN,), np.float32)
    cameras = worlds.cameras
    if not cameras:
        return state
    return spaces.Dict({"state": state, "cameras": _camera_space(cameras)})


def _observations(worlds: Worlds, state: np.ndarray, one: bool):
    """The observations of every world (``one``: of world 0 alone, unbatched)."""
    if not worlds.cameras:
        return state[0] if one else state
    cams = worlds.camera_observations()
    if one:
        cams = {name: {o: a[0] for o, a in imgs.items()} for name, imgs in cams.items()}
        return {"state": state[0], "cameras": cams}
    return {"state": state, "cameras": cams}

#: Defaults of each task: scenario, episode length (s), start offset (m), tilt (rad), box (m).
TASKS: dict[str, dict[str, Any]] = {
    "hover": {"scenario": "hover", "episode_s": 5.0, "offset_m": 0.5, "tilt_rad": 0.1, "box_m": 2.0},
    "waypoints": {"scenario": "waypoints", "episode_s": None, "offset_m": 0.1, "tilt_rad": 0.05, "box_m": 1.5},
    "fault_recovery": {"scenario": "hover", "episode_s": 6.0, "offset_m": 0.1, "tilt_rad": 0.05, "box_m": 2.0},
}


def _overrides(airframe, plant, overrides) -> list[str]:
    out: list[str] = []
    if airframe is not None:
        out.append(f"airframe={airframe}")
    if plant is not None:
        out.append(f"plant.kind={plant}")
    if overrides is None:
        return out
    if isinstance(overrides, dict):
        return out + [f"{k}={_toml(v)}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        raise ValueError('overrides: expected a list of "key=value" strings or a dict, got one string')
    return out + list(overrides)


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(float(v)) if not isinstance(v, int) else str(v)


def _worlds(task: str, n: int, seed: int, autoreset: bool, scenario, airframe, plant, overrides, action, **kw) -> Worlds:
    d = dict(TASKS[task])
    d.update({k: v for k, v in kw.items() if v is not None or k == "episode_s"})
    if scenario is not None:
        d["scenario"] = str(scenario)
    return Worlds(
        task,
        d.pop("scenario"),
        n,
        overrides=_overrides(airframe, plant, overrides),
        action=action,
        seed=seed,
        autoreset=autoreset,
        **d,
    )


def _task_options(task: str, task_kw: dict) -> dict:
    """The task's keyword arguments (``offset_m``, ``tilt_rad``, ``box_m``, ``episode_s``,
    ``onset_s``), with the task's episode length by default; anything else is a TypeError."""
    known = ("offset_m", "tilt_rad", "box_m", "episode_s", "onset_s")
    unknown = set(task_kw) - set(known)
    if unknown:
        raise TypeError(f"unknown argument(s) {sorted(unknown)}")
    return {"episode_s": TASKS[task]["episode_s"], **task_kw}


class QuadsimEnv(gymnasium.Env):
    """One world of a quadsim task as a ``gymnasium.Env`` (see the module's documentation)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str = "hover",
        scenario: str | None = None,
        airframe: str | None = None,
        plant: str | None = None,
        action: str = "rotor_speeds",
        overrides=None,
        **task_kw,
    ):
        self._task = task
        self._args = dict(scenario=scenario, airframe=airframe, plant=plant, overrides=overrides, action=action)
        self._task_kw = _task_options(task, task_kw)
        self._worlds = _worlds(task, 1, 0, False, **self._args, **self._task_kw)
        self.observation_space = _observation_space(self._worlds)
        self.action_space = spaces.Box(-1.0, 1.0, (self._worlds.act_len,), np.float32)

    def _info(self) -> dict[str, Any]:
        status, reason, t = self._worlds.episode_status(0)
        return {"status": status, "reason": reason, "time_s": t}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and "overrides" in options:
            args = dict(self._args)
            args["overrides"] = _overrides(None, None, self._args["overrides"]) + _overrides(None, None, options["overrides"])
            self._worlds = _worlds(self._task, 1, 0 if seed is None else seed, False, **args, **self._task_kw)
        elif seed is not None:
            self._worlds.reset_one(0, seed)
        else:
            self._worlds.reset_one(0)
        return _observations(self._worlds, self._worlds.observations(), True), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float32).reshape(1, -1)
        obs, reward, terminated, truncated = self._worlds.step(a)
        obs = _observations(self._worlds, obs, True)
        return obs, float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info()


class QuadsimVectorEnv(VectorEnv):
    """N worlds of a quadsim task stepped in Rust threads (``NEXT_STEP`` autoreset)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        task: str = "hover",
        scenario: str | None = None,
        airframe: str | None = None,
        plant: str | None = None,
        action: str = "rotor_speeds",
        overrides=None,
        threads: int | None = None,
        **task_kw,
    ):
        kw = _task_options(task, task_kw)
        self._worlds = _worlds(task, num_envs, 0, True, scenario, airframe, plant, overrides, action, threads=threads, **kw)
        self.num_envs = num_envs
        self.single_observation_space = _observation_space(self._worlds)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._worlds.act_len,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):
            for i, s in enumerate(seed):
                self._worlds.reset_one(i, s)
            obs = self._worlds.observations()
        else:
            obs = self._worlds.reset(seed)
        return _observations(self._worlds, obs, False), {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
        obs, reward, terminated, truncated = self._worlds.step(a)
        return _observations(self._worlds, obs, False), reward, terminated, truncated, {}


def _env(task):
    def make(**kw):
        return QuadsimEnv(task=task, **kw)

    return make


def _vec(task):
    def make(num_envs: int = 1, **kw):
        return QuadsimVectorEnv(num_envs=num_envs, task=task, **kw)

    return make


HoverEnv = _env("hover")
WaypointsEnv = _env("waypoints")
FaultRecoveryEnv = _env("fault_recovery")
HoverVectorEnv = _vec("hover")
WaypointsVectorEnv = _vec("waypoints")
FaultRecoveryVectorEnv = _vec("fault_recovery")

#: (Gymnasium id, task, max control steps of an episode at the default scenario's rate).
ENV_IDS = [
    ("quadsim/Hover-v0", "Hover"),
    ("quadsim/Waypoints-v0", "Waypoints"),
    ("quadsim/FaultRecovery-v0", "FaultRecovery"),
]


def register() -> None:
    """Registers the environments with Gymnasium (done on ``import quadsim``)."""
    for env_id, name in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"quadsim.envs:{name}Env",
            vector_entry_point=f"quadsim.envs:{name}VectorEnv",
        )
