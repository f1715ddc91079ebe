#!/usr/bin/env python3
"""Step rate of gym-pybullet-drones for one hovering Crazyflie, as a speed reference.

What it measures
----------------
One Crazyflie 2.x in X configuration (``DroneModel.CF2X``) takes off from its
default spawn point just above the ground plane to a 1 m hover at the origin and
holds it, flown by gym-pybullet-drones' own ``DSLPIDControl``, in a headless
``CtrlAviary`` (``gui=False``, ``record=False``, no obstacles) with the default
physics ``Physics.PYB``: PyBullet integrates the rigid body and runs its
collision detection against the ground plane, and the environment applies the
four rotor thrusts and the yaw torque as external forces each physics step.

This is the loop of the package's ``examples/pid.py`` with one drone, a fixed
set point instead of the circle, and neither ``env.render()`` (which prints a
text block each control step), the real-time ``sync()``, nor the ``Logger`` --
unless ``--logger`` is given, which records the state every control step with
the package's ``Logger`` as pid.py does (kept in memory, not saved).

For each rate setting ``PYB_HZ:CTRL_HZ`` (default: the package's defaults
240:48, and 800:400, the physics and control rates of quadsim's ``hover``
scenario) it flies ``--duration`` simulated seconds ``--repeats`` times, each
time in a new environment, and reports the best repeat (least wall time of the
flight loop):

* ``loop_wall_s``  wall time of the flight loop alone (env.step + controller),
* ``rtf``          simulated seconds per wall second (real-time factor),
* ``physics_steps_per_s``  PyBullet ``stepSimulation`` calls per wall second,
* ``ctrl_steps_per_s``     controller updates (= ``env.step`` calls) per wall second,
* ``loop_cpu_s``   process CPU time of the flight loop (robust to other load),
* ``env_create_s`` time to build the environment and the controller,
* ``final_pos_err_m`` distance from the set point at the end (checks it hovered).

The whole-process time, Python start-up and imports included, is reported as
``process_wall_s`` (time from interpreter start to the end of this script),
and can be had from outside with ``time python3 gpd_step_rate.py ...``.

The last line printed is one JSON object holding all of this.

Setup
-----
gym-pybullet-drones is not published on PyPI; install it from its source tree
(GitHub utiasDSL/gym-pybullet-drones, package version 2.1.0) without its
training extras (stable-baselines3 pulls in torch, not needed here)::

    python3 -m venv venv
    venv/bin/pip install pybullet numpy scipy gymnasium matplotlib transforms3d pillow "setuptools<81"
    venv/bin/pip install --no-deps ./gym-pybullet-drones   # the source checkout

(``setuptools<81`` because BaseAviary imports ``pkg_resources``.)

Usage
-----
    python3 gpd_step_rate.py                      # 30 s, best of 3, 240:48 and 800:400
    python3 gpd_step_rate.py --duration 10 --repeats 5 --rates 800:400
    python3 gpd_step_rate.py --logger             # also log every control step
"""

import argparse
import contextlib
import io
import json
import os
import platform
import sys
import tempfile
import time
import warnings
from importlib.metadata import version

# Taken first so that the imports below count in process_wall_s.
_T_SCRIPT_START = time.perf_counter()

import numpy as np
import pybullet as p

from gym_pybullet_drones.control.DSLPIDControl import DSLPIDControl
from gym_pybullet_drones.envs.CtrlAviary import CtrlAviary
from gym_pybullet_drones.utils.enums import DroneModel, Physics
from gym_pybullet_drones.utils.Logger import Logger

# CtrlAviary declares float32 Box spaces from float64 bounds; gymnasium warns once.
warnings.filterwarnings("ignore", message=".*precision lowered by casting to float32.*")

TARGET_POS = np.array([0.0, 0.0, 1.0])  # hover set point, m (as quadsim's hover)
TARGET_RPY = np.zeros(3)                # level, yaw 0


# [seconds inside pybullet.stepSimulation, whether it is being timed]
_BULLET_S = [0.0, False]


def time_bullet_steps():
    """Wrap pybullet.stepSimulation to add up its wall time (costs ~0.3 us per call)."""
    raw = p.stepSimulation

    def timed(*a, **kw):
        t = time.perf_counter()
        out = raw(*a, **kw)
        _BULLET_S[0] += time.perf_counter() - t
        return out

    p.stepSimulation = timed  # BaseAviary calls it as p.stepSimulation, looked up each call
    _BULLET_S[1] = True


def process_start_wall_s():
    """Wall seconds since this process started (from /proc, Linux only), else None."""
    try:
        with open("/proc/self/stat") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime_s = float(f.read().split()[0])
        return uptime_s - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def fly_once(pyb_hz, ctrl_hz, duration_s, use_logger):
    """Build a fresh env, fly the hover for duration_s, and return the timings."""
    t0 = time.perf_counter()
    # BaseAviary.__init__ prints the URDF parameters; keep them off our output.
    with contextlib.redirect_stdout(io.StringIO()):
        env = CtrlAviary(drone_model=DroneModel.CF2X,
                         num_drones=1,
                         physics=Physics.PYB,
                         pyb_freq=pyb_hz,
                         ctrl_freq=ctrl_hz,
                         gui=False,
                         record=False,
                         obstacles=False,
                         user_debug_gui=False)
        ctrl = DSLPIDControl(drone_model=DroneModel.CF2X)
        # Logger.__init__ makes its output folder; point it at the temp dir.
        logger = (Logger(logging_freq_hz=ctrl_hz, num_drones=1,
                         duration_sec=int(np.ceil(duration_s)),
                         output_folder=os.path.join(tempfile.gettempdir(), "gpd_step_rate"))
                  if use_logger else None)
    env_create_s = time.perf_counter() - t0

    n_ctrl = int(round(duration_s * ctrl_hz))  # env.step calls
    action = np.zeros((1, 4))                  # RPMs; zero for the very first step
    control_log = np.hstack([TARGET_POS, TARGET_RPY, np.zeros(6)])

    env_step_s = 0.0                           # wall time inside env.step (physics side)
    clock = time.perf_counter
    _BULLET_S[0] = 0.0
    w0, c0 = clock(), time.process_time()
    for i in range(n_ctrl):
        # One env.step = PYB_STEPS_PER_CTRL PyBullet steps with the same RPMs.
        t = clock()
        obs, _, _, _, _ = env.step(action)
        env_step_s += clock() - t
        action[0, :], _, _ = ctrl.computeControlFromState(
            control_timestep=env.CTRL_TIMESTEP,
            state=obs[0],
            target_pos=TARGET_POS,
            target_rpy=TARGET_RPY)
        if logger is not None:
            logger.log(drone=0, timestamp=i / ctrl_hz, state=obs[0], control=control_log)
    loop_wall_s = clock() - w0
    loop_cpu_s = time.process_time() - c0

    # Simulated time actually advanced, from the env's own counter of physics steps.
    n_phys = env.step_counter
    sim_s = n_phys * env.PYB_TIMESTEP
    final_err = float(np.linalg.norm(obs[0][0:3] - TARGET_POS))
    env.close()
    return {
        "loop_wall_s": loop_wall_s,
        "loop_cpu_s": loop_cpu_s,
        "env_create_s": env_create_s,
        "sim_s": sim_s,
        "physics_steps": n_phys,
        "ctrl_steps": n_ctrl,
        "rtf": sim_s / loop_wall_s,
        "physics_steps_per_s": n_phys / loop_wall_s,
        "ctrl_steps_per_s": n_ctrl / loop_wall_s,
        # Split of the loop: env.step (force application, stepSimulation, state read-back)
        # versus the rest (DSLPIDControl in numpy/scipy, and the Logger if on).
        "env_step_s": env_step_s,
        "controller_etc_s": loop_wall_s - env_step_s,
        "physics_steps_per_env_step_s": n_phys / env_step_s,
        # Time inside pybullet.stepSimulation alone (only with --time-bullet).
        "bullet_step_s": _BULLET_S[0] if _BULLET_S[1] else None,
        "final_pos_err_m": final_err,
    }


def parse_rates(text):
    """'240:48,800:400' -> [(240, 48), (800, 400)]"""
    rates = []
    for item in text.split(","):
        pyb_hz, ctrl_hz = (int(x) for x in item.split(":"))
        if pyb_hz % ctrl_hz:
            sys.exit(f"physics rate {pyb_hz} must be a multiple of control rate {ctrl_hz}")
        rates.append((pyb_hz, ctrl_hz))
    return rates


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per flight (30)")
    ap.add_argument("--repeats", type=int, default=3, help="flights per rate setting; the best is kept (3)")
    ap.add_argument("--rates", type=parse_rates, default=parse_rates("240:48,800:400"),
                    help="comma-separated PHYSICS_HZ:CONTROL_HZ settings (240:48,800:400)")
    ap.add_argument("--logger", action="store_true",
                    help="record every control step with the package's Logger, as examples/pid.py does")
    ap.add_argument("--time-bullet", action="store_true",
                    help="also time pybullet.stepSimulation alone (adds a wrapper call per physics step)")
    args = ap.parse_args()
    if args.time_bullet:
        time_bullet_steps()

    startup_before_script_s = process_start_wall_s()
    imports_s = time.perf_counter() - _T_SCRIPT_START

    results = []
    for pyb_hz, ctrl_hz in args.rates:
        runs = [fly_once(pyb_hz, ctrl_hz, args.duration, args.logger) for _ in range(args.repeats)]
        best = min(runs, key=lambda r: r["loop_wall_s"])
        results.append({
            "pyb_hz": pyb_hz,
            "ctrl_hz": ctrl_hz,
            "best": best,
            "all_loop_wall_s": [r["loop_wall_s"] for r in runs],
        })

    process_wall_s = process_start_wall_s()
    if process_wall_s is None:
        process_wall_s = time.perf_counter() - _T_SCRIPT_START

    print(f"gym-pybullet-drones {version('gym-pybullet-drones')} (pybullet {version('pybullet')}) "
          f"hover, cf2x, DSLPIDControl, Physics.PYB, headless, {args.duration:g} s simulated, "
          f"best of {args.repeats}{', with Logger' if args.logger else ''}")
    header = (f"{'phys:ctrl Hz':>13} {'loop wall s':>11} {'RTF':>8} {'phys steps/s':>13} "
              f"{'ctrl steps/s':>13} {'loop cpu s':>10} {'env.step s':>10} {'bullet s':>8} "
              f"{'env s':>6} {'err m':>7}")
    print(header)
    for r in results:
        b = r["best"]
        bullet = "-" if b["bullet_step_s"] is None else f"{b['bullet_step_s']:.3f}"
        print(f"{r['pyb_hz']:>7}:{r['ctrl_hz']:<5} {b['loop_wall_s']:>11.3f} {b['rtf']:>8.1f} "
              f"{b['physics_steps_per_s']:>13.0f} {b['ctrl_steps_per_s']:>13.0f} "
              f"{b['loop_cpu_s']:>10.3f} {b['env_step_s']:>10.3f} "
              f"{bullet:>8} "
              f"{b['env_create_s']:>6.3f} {b['final_pos_err_m']:>7.4f}")
    print(f"imports {imports_s:.3f} s; whole process so far {process_wall_s:.3f} s"
          + (f" (interpreter start before the script: {startup_before_script_s - imports_s:.3f} s)"
             if startup_before_script_s is not None else ""))

    summary = {
        "bench": "gym_pybullet_drones_hover_rate",
        "versions": {
            "gym_pybullet_drones": version("gym-pybullet-drones"),
            "pybullet": version("pybullet"),
            "numpy": np.__version__,
            "python": platform.python_version(),
            "pybullet_api": p.getAPIVersion(),
        },
        "drone": "cf2x", "controller": "DSLPIDControl", "physics": "PYB",
        "duration_s": args.duration, "repeats": args.repeats, "logger": args.logger,
        "time_bullet": args.time_bullet,
        "loadavg_1m": os.getloadavg()[0],
        "imports_s": imports_s,
        "process_wall_s": process_wall_s,
        "results": results,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
