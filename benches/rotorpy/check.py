#!/usr/bin/env python3
"""quadsim's rigid-plant aerodynamics against RotorPy (rotorpy from PyPI), term by term.

Both sides fly RotorPy's Crazyflie (``rotorpy/vehicles/crazyflie_params.py``; quadsim's copy is
``benches/rotorpy/rotorpy_cf.urdf``, every number cited there).

1. **Wrench.** For 100 random states (rotor speeds, body rates, body-frame airspeeds), the body
   force and torque of ``quadsim.held_wrench`` against RotorPy's
   ``Multirotor.compute_body_wrench``: once with RotorPy's parameters as published (rotor drag
   and induced inflow on; translational lift, flapping and body drag zero), once with every term
   on (``k_h``, ``k_flap``, ``c_D`` set on both sides). Tolerance 1e-9 N and N m.
2. **Wind step.** A 10 s hover at 1 m in a 5 m/s wind from t = 0, RotorPy's ``SE3Control`` with
   its Crazyflie gains against quadsim's ``geometric`` with the same gains (``rate_feedforward =
   false``: RotorPy's law): the tilt at 10 s within 0.05 deg.
3. **Circle.** A 1 m circle at 0.2 Hz for 10 s, same controllers: the RMS position error within
   10 % of RotorPy's.

RotorPy is stepped the way its ``simulate`` does (``Multirotor.step``: scipy's RK45 over each
control period, the wind in the state), at quadsim's control rate (400 Hz); quadsim flies its
rigid plant (rapier, 800 Hz physics). Prints a table; exits 1 when a figure is outside its
tolerance, 2 when a dependency is missing.

    python benches/rotorpy/check.py [--quick]
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
from pathlib import Path

try:
    import numpy as np
    import quadsim
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
except ImportError as e:  # pragma: no cover - the message is the point
    print(f"check.py: {e}: install numpy, rotorpy (PyPI) and quadsim (pip install ./python)", file=sys.stderr)
    sys.exit(2)

ROOT = Path(__file__).resolve().parents[2]
AIRFRAME = Path(__file__).resolve().parent / "rotorpy_cf.urdf"
CONTROL_HZ = 400.0
G = 9.81  # RotorPy's gravity, quadsim's default vehicle.gravity_m_s2

WRENCH_TOL = 1e-9  # N, N m
TILT_TOL_DEG = 0.05
CIRCLE_REL_TOL = 0.10

# Every term on: values of the Crazyflie's order (RotorPy's own file has them at zero).
ALL_TERMS = {"k_h": 1.5e-5, "k_flap": 2.0e-9, "c_Dx": 1.0e-3, "c_Dy": 1.2e-3, "c_Dz": 2.0e-3}


def scenario_toml(body: str = "", duration_s: float = 10.0) -> str:
    """A rigid-plant scenario on RotorPy's Crazyflie, no ground (RotorPy has none here)."""
    return f"""
name = "rotorpy-check"
duration = {duration_s}
airframe = "{AIRFRAME.as_posix()}"
[rates]
control_hz = {CONTROL_HZ}
[plant]
kind = "rigid"
[plant.rigid]
ground = false
start_at_hover_speed = true
{body}
"""


def overrides_for(terms: dict) -> dict:
    """quadsim's keys for RotorPy's extra coefficients."""
    if not terms:
        return {}
    return {
        "plant.rigid.aero.translational_lift_kg_m": terms["k_h"],
        "plant.rigid.aero.flapping_kg_m_rad": terms["k_flap"],
        "plant.rigid.aero.body_drag": "coefficients",
        "plant.rigid.aero.body_drag_n_s2_m2": [terms["c_Dx"], terms["c_Dy"], terms["c_Dz"]],
    }


def wrench_check(terms: dict, n: int, rng: np.random.Generator) -> float:
    """Largest |quadsim - RotorPy| over n random states, N or N m."""
    params = copy.deepcopy(quad_params)
    params.update(terms)
    vehicle = Multirotor(params, aero=True)
    toml = scenario_toml()
    over = overrides_for(terms)
    worst = 0.0
    for _ in range(n):
        speeds = rng.uniform(0.0, 2500.0, 4)
        rates = rng.uniform(-10.0, 10.0, 3)
        airspeed = rng.uniform(-10.0, 10.0, 3)
        f_ref, m_ref = vehicle.compute_body_wrench(rates, speeds, airspeed)
        f, m = quadsim.held_wrench(speeds, rates, airspeed, overrides=over, toml=toml)
        worst = max(worst, float(np.max(np.abs(np.array(f) - f_ref))), float(np.max(np.abs(np.array(m) - m_ref))))
    return worst


def rotorpy_flight(trajectory, wind_m_s, duration_s: float, x0):
    """RotorPy's Crazyflie under SE3Control: times and positions, attitude quaternions (x, y, z, w)."""
    vehicle = Multirotor(quad_params, aero=True)
    controller = SE3Control(quad_params)
    hover = math.sqrt(quad_params["mass"] * G / (4 * quad_params["k_eta"]))
    state = {
        "x": np.array(x0, dtype=float),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.array(wind_m_s, dtype=float),
        "rotor_speeds": np.full(4, hover),
    }
    dt = 1.0 / CONTROL_HZ
    steps = int(round(duration_s * CONTROL_HZ))
    pos_err = []
    for k in range(steps):
        t = k * dt
        flat = trajectory.update(t)
        pos_err.append(np.linalg.norm(state["x"] - flat["x"]))
        control = controller.update(t, state, flat)
        state = vehicle.step(state, control, dt)
        state["wind"] = np.array(wind_m_s, dtype=float)
    return state, np.array(pos_err)


def quadsim_flight(reference: str, wind_m_s, duration_s: float, x0):
    """quadsim's geometric with RotorPy's gains on the rigid plant: the last row and the errors."""
    kp = SE3Control(quad_params)
    body = f"""
[initial]
position_m = {list(map(float, x0))}
{reference}
[[wind.layers]]
kind = "constant"
velocity_m_s = {list(map(float, wind_m_s))}
[controller]
kind = "geometric"
[controller.geometric]
k_x_1_s2 = {list(map(float, kp.kp_pos))}
k_v_1_s = {list(map(float, kp.kd_pos))}
k_r_1_s2 = {[float(kp.kp_att)] * 3}
k_omega_1_s = {[float(kp.kd_att)] * 3}
max_tilt_deg = 80.0
rate_feedforward = false
"""
    sim = quadsim.Simulation(toml=scenario_toml(body, duration_s))
    sim.run(sim.controller())
    if sim.status != "completed":
        raise SystemExit(f"quadsim run ended {sim.status}: {sim.reason}")
    log = sim.log()
    err = np.sqrt((log["x"] - log["ref_x"]) ** 2 + (log["y"] - log["ref_y"]) ** 2 + (log["z"] - log["ref_z"]) ** 2)
    return log, err


def tilt_deg_from_xyzw(q) -> float:
    x, y, _z, w = q
    # Body z in the world: its z component is 1 - 2 (x^2 + y^2).
    return math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y)))))


def tilt_deg_from_wxyz(qw, qx, qy, qz) -> float:
    return tilt_deg_from_xyzw((qx, qy, qz, qw))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the wrench check only")
    args = ap.parse_args()
    rng = np.random.default_rng(20261224)
    rows = []
    ok = True

    for label, terms in [("RotorPy's Crazyflie", {}), ("every term on", ALL_TERMS)]:
        worst = wrench_check(terms, 100, rng)
        good = worst <= WRENCH_TOL
        ok &= good
        rows.append((f"wrench, 100 states, {label}", f"{worst:.3e} N / N m", f"<= {WRENCH_TOL:g}", good))

    if not args.quick:
        x0 = [0.0, 0.0, 1.0]
        state, _ = rotorpy_flight(HoverTraj(x0=np.array(x0)), [5.0, 0.0, 0.0], 10.0, x0)
        tilt_ref = tilt_deg_from_xyzw(state["q"])
        hover_ref = "[reference]\ninitial = { position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }\n"
        log, _ = quadsim_flight(hover_ref, [5.0, 0.0, 0.0], 10.0, x0)
        tilt = tilt_deg_from_wxyz(log["qw"][-1], log["qx"][-1], log["qy"][-1], log["qz"][-1])
        good = abs(tilt - tilt_ref) <= TILT_TOL_DEG
        ok &= good
        rows.append(("5 m/s wind step, tilt at 10 s", f"{tilt:.6f} vs {tilt_ref:.6f} deg", f"+-{TILT_TOL_DEG} deg", good))
        offset = math.hypot(log["x"][-1], log["y"][-1])
        offset_ref = math.hypot(state["x"][0], state["x"][1])
        rows.append(("5 m/s wind step, offset at 10 s", f"{offset:.6f} vs {offset_ref:.6f} m", "(shown)", True))

        centre = [0.0, 0.0, 1.0]
        traj = ThreeDCircularTraj(center=np.array(centre), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([0.2, 0.2, 0.0]))
        _, err_ref = rotorpy_flight(traj, [0.0, 0.0, 0.0], 10.0, [1.0, 0.0, 1.0])
        circle = (
            "[reference.trajectory]\nkind = \"circle\"\ncentre_m = [0.0, 0.0, 1.0]\nradius_m = 1.0\nperiod_s = 5.0\n"
        )
        _, err = quadsim_flight(circle, [0.0, 0.0, 0.0], 10.0, [1.0, 0.0, 1.0])
        rms, rms_ref = float(np.sqrt(np.mean(err**2))), float(np.sqrt(np.mean(err_ref**2)))
        good = abs(rms - rms_ref) <= CIRCLE_REL_TOL * rms_ref
        ok &= good
        rows.append(("circle 1 m at 0.2 Hz, RMS error", f"{rms:.6f} vs {rms_ref:.6f} m", f"+-{CIRCLE_REL_TOL:.0%}", good))

    width = max(len(r[0]) for r in rows)
    print(f"{'check':<{width}}  {'quadsim vs RotorPy':<30}  {'tolerance':<12}  verdict")
    for name, value, tol, good in rows:
        print(f"{name:<{width}}  {value:<30}  {tol:<12}  {'ok' if good else 'OUTSIDE'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
