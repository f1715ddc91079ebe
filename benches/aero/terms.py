#!/usr/bin/env python3
"""The size of each aerodynamic term of quadsim's rigid plant on cf2x, for the README table.

Three flights of the rigid plant (cf2x.urdf with gym-pybullet-drones' aerodynamics, the
`geometric` controller with the gains it derives): a hover at 1 m in a 5 m/s wind step; a hover
in a 3 m/s wind (the same air-relative state as 3 m/s forward flight in still air); a hover at
1 m in still air where rotor 1 loses half its thrust at 2 s, flown by `proposed` (`geometric`
falls to the floor there). At every logged row from 5 s on
(from the onset for the rotor loss) the body wrench is evaluated by `quadsim.held_wrench` with
every term, and again with one term off; the term's size is the largest force difference over
the weight (and torque over weight x arm). Ground effect is also given at 0.1 m.

    python benches/aero/terms.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import quadsim

ROOT = Path(__file__).resolve().parents[2]
CF2X = (ROOT / "urdf" / "cf2x.urdf").as_posix()
G = 9.81


def toml(body: str, controller: str = "geometric") -> str:
    return f"""
name = "aero-terms"
duration = 10.0
airframe = "{CF2X}"
[plant]
kind = "rigid"
[plant.rigid]
start_at_hover_speed = true
[initial]
position_m = [0.0, 0.0, 1.0]
[reference]
initial = {{ position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }}
[controller]
kind = "{controller}"
{body}
"""


def wind(v: float) -> str:
    return f'[[wind.layers]]\nkind = "constant"\nvelocity_m_s = [{v}, 0.0, 0.0]\n'


FLIGHTS = {
    "hover in a 5 m/s wind": (toml(wind(5.0)), 5.0),
    "3 m/s forward flight": (toml(wind(3.0)), 5.0),
    "after a 50 % rotor loss": (
        toml(
            '[[faults.rotor]]\nrotor = 1\nstart_s = 2.0\neffect = { kind = "loss_of_effectiveness", fraction = 0.5 }\n',
            "proposed",
        ),
        2.0,
    ),
}

TERMS = {
    "rotor drag (k_d)": {"plant.rigid.aero.rotor_drag_kg_rad": 0.0},
    "induced inflow (k_z)": {"plant.rigid.aero.induced_inflow_kg_rad": 0.0},
    "ground effect (empirical)": {"plant.rigid.aero.ground_effect": "none"},
    "rotor gyroscopic torque": {"plant.rigid.motor.rotor_inertia": False},
}
# Terms cf2x does not carry, added to show what they would be: the box drag (quadsim's older
# default, Cd = 1) replaces none.
ADDED = {"collision-box body drag (Cd = 1)": {"plant.rigid.aero.body_drag": "box"}}


def rot_world_to_body(qw, qx, qy, qz):
    # Body-to-world rotation matrix of (w, x, y, z); its transpose maps world to body.
    return np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
            [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
            [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)],
        ]
    ).T


def states(text: str, from_s: float):
    sim = quadsim.Simulation(toml=text)
    sim.run(sim.controller())
    log = sim.log()
    print(f"<!-- flight: {sim.status} {sim.reason or ''}; height {log['z'].min():.3f} to {log['z'].max():.3f} m -->")
    mass = sim.airframe["mass_kg"]
    arm = sim.airframe["arm_length_m"]
    out = []
    for k in range(0, len(log["t"]), 8):
        if log["t"][k] < from_s:
            continue
        rt = rot_world_to_body(log["qw"][k], log["qx"][k], log["qy"][k], log["qz"][k])
        v = np.array([log["vx"][k], log["vy"][k], log["vz"][k]])
        w = np.array([log.get("wind_x", np.zeros_like(log["t"]))[k], log.get("wind_y", np.zeros_like(log["t"]))[k], log.get("wind_z", np.zeros_like(log["t"]))[k]])
        speeds = [log[f"w{i}"][k] for i in range(1, 5)]
        out.append(
            dict(
                speeds=speeds,
                rates=[log["p"][k], log["q"][k], log["r"][k]],
                v_air=list(rt @ (v - w)),
                up=list(rt @ np.array([0.0, 0.0, 1.0])),
                height=log["z"][k],
            )
        )
    return out, mass, arm, text


def size(sts, mass, arm, text, off: dict, base: dict | None = None):
    worst_f = worst_m = 0.0
    for s in sts:
        kw = dict(toml=text, up_body=s["up"], height_m=s["height"])
        f0, m0 = quadsim.held_wrench(s["speeds"], s["rates"], s["v_air"], overrides=base or {}, **kw)
        f1, m1 = quadsim.held_wrench(s["speeds"], s["rates"], s["v_air"], overrides={**(base or {}), **off}, **kw)
        worst_f = max(worst_f, float(np.linalg.norm(np.subtract(f0, f1))))
        worst_m = max(worst_m, float(np.linalg.norm(np.subtract(m0, m1))))
    weight = mass * G
    return worst_f / weight, worst_m / (weight * arm)


def main() -> None:
    flights = {name: states(text, t0) for name, (text, t0) in FLIGHTS.items()}
    print("| term | " + " | ".join(flights) + " |")
    print("|---|" + "---|" * len(flights))
    for term, off in TERMS.items():
        cells = []
        for name, (sts, mass, arm, text) in flights.items():
            f, m = size(sts, mass, arm, text, off)
            cells.append(f"{100 * f:.2f} % / {100 * m:.2f} %")
        print(f"| {term} | " + " | ".join(cells) + " |")
    for term, on in ADDED.items():
        cells = []
        for name, (sts, mass, arm, text) in flights.items():
            f, m = size(sts, mass, arm, text, {"plant.rigid.aero.body_drag": "auto"}, base=on)
            cells.append(f"{100 * f:.2f} % / {100 * m:.2f} %")
        print(f"| {term} | " + " | ".join(cells) + " |")
    # Ground effect near the floor, hover speeds, level.
    sts, mass, arm, text = flights["hover in a 5 m/s wind"]
    s = dict(sts[-1])
    for h in (0.1, 0.5, 1.0):
        f0, _ = quadsim.held_wrench(s["speeds"], [0, 0, 0], [0, 0, 0], toml=text, up_body=[0, 0, 1], height_m=h)
        f1, _ = quadsim.held_wrench(s["speeds"], [0, 0, 0], [0, 0, 0], toml=text, up_body=[0, 0, 1], height_m=h, overrides={"plant.rigid.aero.ground_effect": "none"})
        print(f"ground effect at {h} m: {100 * (f0[2] / f1[2] - 1):.3f} % of the thrust")
    print("(force over the weight / torque over weight x arm; the largest over the flight)")


if __name__ == "__main__":
    main()
