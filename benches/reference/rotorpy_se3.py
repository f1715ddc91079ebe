#!/usr/bin/env python3
"""Reference tracking errors of RotorPy's SE(3) controller on quadsim's trajectories.

What this measures
------------------
RotorPy (https://github.com/spencerfolk/rotorpy, PyPI ``rotorpy``) ships a geometric
SE(3) tracking controller (``rotorpy.controllers.quadrotor_control.SE3Control``, Lee, Leok
and McClamroch 2010, with position/velocity/acceleration feed-forward) and a Crazyflie 2.0
parameter set (``rotorpy.vehicles.crazyflie_params.quad_params``). This script flies that
controller, with its stock gains, on the RotorPy Crazyflie through two references that are
defined exactly as quadsim defines them, and prints the position tracking RMSE over the
laps after the first one:

* ``figure_eight``: quadsim's ``assets/scenarios/figure_eight.toml``, the lemniscate of
  Gerono ``x = cx + a_x sin(w tau)``, ``y = cy + a_y sin(2 w tau)``, ``z = cz`` with
  ``tau = t - start_s``, ``w = 2 pi / period_s``; centre (0, 0, 1.5) m, half sizes
  (1.5, 0.75) m, period 10 s, start 4 s, fixed yaw 0, run 34 s, metric window [14, 34] s
  (laps 2 and 3). Before ``start_s`` the reference rests at the centre; at ``start_s`` its
  velocity jumps to (a_x w, 2 a_y w), as in quadsim's ``figure_eight.rs``.
* ``circle``: quadsim's ``kind = "circle"`` (``circle.rs``), radius 2 m at 1 m/s tangential
  speed (period 4 pi s = 12.566 s) in the horizontal plane at 1.5 m, centre (0, 0, 1.5),
  phase 0 (start point (2, 0, 1.5)), start 4 s, fixed yaw 0, metric window
  [start + T, start + 3 T] = [16.566, 41.699] s (laps 2 and 3), run 42 s.

The RMSE is computed as quadsim's ``metrics.rs`` does: error = reference - TRUE state at the
same instant, over every sample whose time lies in the closed window, per axis
``sqrt(mean(e_i^2))``. quadsim reports only the per-axis values; the 3-D figure printed here
is the RMSE of the error norm, ``sqrt(mean(|e|^2)) = sqrt(rmse_x^2 + rmse_y^2 + rmse_z^2)``.

Each case is flown with RotorPy's default aerodynamics (``Multirotor(aero=True)``: for the
Crazyflie parameters the parasitic frame drag c_D is zero, so this is rotor drag ("H force",
k_d) and induced inflow (k_z); translational lift and flapping are zero) and with
``aero=False`` (no aerodynamic force besides thrust and rotor torque). The controller reads
the true state (``use_mocap=False``; the motion-capture and IMU models RotorPy always builds
are only logged, never fed back) and the motor noise of the parameter set is zero, so the
runs are deterministic.

Rates: RotorPy calls the controller once per simulation step, holds the motor-speed command
over the step (zero-order hold) and integrates the rigid body plus first-order motors
(tau_m) with scipy's RK45 over each step. ``--sim-rate`` sets that rate (RotorPy's
``Environment`` default is 100 Hz, the default here too; quadsim's scenarios control at
400 Hz).

Initial condition: by default the vehicle starts at rest, level, at the trajectory's start
point with every rotor at hover speed, and hovers there until ``start_s`` (the reference
holds the start point before ``start_s``, as in quadsim). ``--takeoff`` instead starts it
1.5 m lower (z = 0, directly below the start point, as quadsim's vehicle starts on the
ground there) and lets the controller climb during the first ``start_s`` seconds. RotorPy
has no ground contact here (``enable_ground`` is False), which does not matter for a climb.
The metric window excludes the first lap either way.

Usage::

    python se3_reference.py                 # both trajectories, aero on and off, 100 Hz
    python se3_reference.py --sim-rate 400  # at quadsim's control rate
    python se3_reference.py --takeoff --json results.json

Requires only ``rotorpy`` (and its dependency ``numpy``). Tested with rotorpy 3.0.0.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from dataclasses import dataclass
from importlib.metadata import version

import numpy as np

from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.vehicles.crazyflie_params import quad_params as CRAZYFLIE_PARAMS
from rotorpy.vehicles.multirotor import Multirotor
from rotorpy.world import World

# --------------------------------------------------------------------------------------------
# References, written as quadsim's sim/core/src/trajectory/{figure_eight,circle}.rs.
# Each object implements RotorPy's trajectory interface: update(t) -> flat-output dict.
# --------------------------------------------------------------------------------------------


def _flat(x, v, a, j, s, yaw=0.0):
    """A RotorPy flat-output dict (fixed yaw: its rates are zero)."""
    return {
        "x": np.asarray(x, dtype=float),
        "x_dot": np.asarray(v, dtype=float),
        "x_ddot": np.asarray(a, dtype=float),
        "x_dddot": np.asarray(j, dtype=float),
        "x_ddddot": np.asarray(s, dtype=float),
        "yaw": float(yaw),
        "yaw_dot": 0.0,
        "yaw_ddot": 0.0,
    }


def _sine(amp, w, tau):
    """Value and first four time derivatives of amp sin(w tau)."""
    s, c = math.sin(w * tau), math.cos(w * tau)
    return (amp * s, amp * w * c, -amp * w**2 * s, -amp * w**3 * c, amp * w**4 * s)


class FigureEight:
    """quadsim's ``kind = "figure_eight"``: x = cx + a_x sin(w tau), y = cy + a_y sin(2 w tau)."""

    def __init__(self, centre_m, half_size_m, period_s, start_s):
        self.centre = np.asarray(centre_m, dtype=float)
        self.half = tuple(float(h) for h in half_size_m)
        self.omega = 2.0 * math.pi / period_s
        self.start_s = float(start_s)

    def start_point(self):
        return self.centre.copy()

    def update(self, t):
        d = np.zeros((5, 3))  # rows: position offset, velocity, acceleration, jerk, snap
        if t >= self.start_s:  # at rest at the centre before the start
            tau = t - self.start_s
            d[:, 0] = _sine(self.half[0], self.omega, tau)
            d[:, 1] = _sine(self.half[1], 2.0 * self.omega, tau)
        return _flat(self.centre + d[0], d[1], d[2], d[3], d[4])


class Circle:
    """quadsim's ``kind = "circle"`` in the xy plane: centre + r (cos theta, sin theta, 0)."""

    def __init__(self, centre_m, radius_m, period_s, start_s, phase_rad=0.0):
        self.centre = np.asarray(centre_m, dtype=float)
        self.r = float(radius_m)
        self.omega = 2.0 * math.pi / period_s
        self.start_s = float(start_s)
        self.phase = float(phase_rad)

    def start_point(self):
        return self.update(0.0)["x"]

    def update(self, t):
        moving = t >= self.start_s  # rests at the start point (theta = phase) before the start
        theta = (self.omega * (t - self.start_s) if moving else 0.0) + self.phase
        c, s = math.cos(theta), math.sin(theta)
        r, w = self.r, self.omega
        pos = self.centre + r * np.array([c, s, 0.0])
        if not moving:
            z = np.zeros(3)
            return _flat(pos, z, z, z, z)
        vel = r * w * np.array([-s, c, 0.0])
        acc = -r * w**2 * np.array([c, s, 0.0])
        jerk = r * w**3 * np.array([s, -c, 0.0])
        snap = r * w**4 * np.array([c, s, 0.0])
        return _flat(pos, vel, acc, jerk, snap)


@dataclass
class Case:
    """One trajectory with its run length and metric window (s)."""

    name: str
    trajectory: object
    duration_s: float
    window_s: tuple


def quadsim_cases():
    """The two references, with quadsim's timing."""
    fig8 = Case(
        name="figure_eight",
        trajectory=FigureEight(centre_m=[0.0, 0.0, 1.5], half_size_m=[1.5, 0.75], period_s=10.0, start_s=4.0),
        duration_s=34.0,
        window_s=(14.0, 34.0),  # figure_eight.toml [metrics] window_s: laps 2 and 3
    )
    radius_m, speed_m_s, start_s = 2.0, 1.0, 4.0
    period_s = 2.0 * math.pi * radius_m / speed_m_s  # 4 pi = 12.566 s
    circle = Case(
        name="circle",
        trajectory=Circle(centre_m=[0.0, 0.0, 1.5], radius_m=radius_m, period_s=period_s, start_s=start_s),
        duration_s=42.0,
        window_s=(start_s + period_s, start_s + 3.0 * period_s),  # laps 2 and 3
    )
    return [fig8, circle]


# --------------------------------------------------------------------------------------------
# Simulation and metrics
# --------------------------------------------------------------------------------------------


def hover_rotor_speed(params):
    """Rotor speed, rad/s, at which the rotors carry the weight (RotorPy uses g = 9.81)."""
    return math.sqrt(params["mass"] * 9.81 / (params["num_rotors"] * params["k_eta"]))


def fly(case, aero, sim_rate_hz, takeoff, params=CRAZYFLIE_PARAMS):
    """Flies SE3Control on `case`; returns RotorPy's result dict and the wall time, s."""
    params = copy.deepcopy(params)
    start = np.asarray(case.trajectory.start_point(), dtype=float)
    x0 = start.copy()
    if takeoff:
        x0[2] = 0.0  # on the "ground" directly below the start point (no ground model)
    initial_state = {
        "x": x0,
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),  # [i, j, k, w]: level, yaw 0
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(params["num_rotors"], hover_rotor_speed(params)),
    }
    vehicle = Multirotor(params, initial_state=initial_state, control_abstraction="cmd_motor_speeds", aero=aero)
    controller = SE3Control(params)
    # Free space large enough for both paths (the bounds only matter for plotting).
    world = World.empty((-5.0, 5.0, -5.0, 5.0, -1.0, 5.0))
    env = Environment(
        vehicle=vehicle,
        controller=controller,
        trajectory=case.trajectory,
        world=world,
        sim_rate=sim_rate_hz,
    )
    wall = time.perf_counter()
    # use_mocap=False: the controller gets the true state; terminate=False: run to t_final.
    result = env.run(t_final=case.duration_s, use_mocap=False, terminate=False, plot=False)
    return result, time.perf_counter() - wall


def tracking_rmse(result, window_s):
    """RMSE of reference - true position over the closed window: per axis and of the norm, m."""
    t = np.asarray(result["time"])
    err = np.asarray(result["flat"]["x"]) - np.asarray(result["state"]["x"])
    # RotorPy accumulates its clock (t += dt), so sample times drift by round-off; a small
    # tolerance keeps the window's end samples, as quadsim's exact step times do.
    eps = 1e-9
    mask = (t >= window_s[0] - eps) & (t <= window_s[1] + eps)
    e = err[mask]
    per_axis = np.sqrt(np.mean(e**2, axis=0))
    norm = float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
    return {
        "x": float(per_axis[0]),
        "y": float(per_axis[1]),
        "z": float(per_axis[2]),
        "norm3d": norm,
        "max_norm": float(np.max(np.linalg.norm(e, axis=1))),
        "samples": int(mask.sum()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-rate", type=float, default=100.0, help="simulation = control rate, Hz (default 100)")
    ap.add_argument("--takeoff", action="store_true", help="start 1.5 m below the start point and climb")
    ap.add_argument("--cases", default="figure_eight,circle", help="comma-separated: figure_eight, circle")
    ap.add_argument("--json", help="also write the results to this JSON file")
    args = ap.parse_args(argv)

    wanted = {c.strip() for c in args.cases.split(",") if c.strip()}
    cases = [c for c in quadsim_cases() if c.name in wanted]
    print(
        f"rotorpy {version('rotorpy')}, SE3Control on crazyflie_params, "
        f"sim/control rate {args.sim_rate:g} Hz, "
        f"start {'on the ground below the start point (take-off)' if args.takeoff else 'at rest on the start point'}"
    )
    print(f"{'trajectory':<13} {'aero':<5} {'window [s]':<17} {'3-D RMSE':>9} {'x':>9} {'y':>9} {'z':>9} "
          f"{'max |e|':>9} {'n':>6}  exit")
    rows = []
    for case in cases:
        for aero in (True, False):
            result, wall = fly(case, aero=aero, sim_rate_hz=args.sim_rate, takeoff=args.takeoff)
            m = tracking_rmse(result, case.window_s)
            w = f"[{case.window_s[0]:.3f}, {case.window_s[1]:.3f}]"
            print(f"{case.name:<13} {'on' if aero else 'off':<5} {w:<17} {m['norm3d']:9.4f} {m['x']:9.4f} "
                  f"{m['y']:9.4f} {m['z']:9.5f} {m['max_norm']:9.4f} {m['samples']:6d}  "
                  f"{result['exit'].name} ({wall:.1f} s wall)")
            rows.append({"trajectory": case.name, "aero": aero, "sim_rate_hz": args.sim_rate,
                         "takeoff": args.takeoff, "window_s": list(case.window_s),
                         "exit": result["exit"].name, "rmse_m": m})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
