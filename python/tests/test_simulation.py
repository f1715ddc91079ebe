"""quadsim.Simulation: stepping, controllers in the loop, logs, determinism."""

import csv
import math
import subprocess

import numpy as np
import pytest

import quadsim
from conftest import REPO, URDF

AIRFRAMES = ["x_quad.urdf", "cf2x.urdf", "hex.urdf"]


@pytest.mark.parametrize("urdf", AIRFRAMES)
def test_hover_thrust_equal_to_weight_keeps_the_vehicle_still(urdf):
    # Started at hover speed in the air, a wrench of exactly the weight: the specific force
    # reads g and the vehicle stays where it is (drift from the motor-speed rounding only).
    sim = quadsim.Simulation("hover", [f"airframe={URDF / urdf}", "duration=1", "initial.position_m=[0, 0, 2]",
                                       "plant.rigid.start_at_hover_speed=true"])
    w = sim.airframe["weight_n"]
    g = sim.airframe["gravity_m_s2"]
    sim.step(wrench=[w, 0, 0, 0], steps=sim.total_steps)
    assert sim.status == "completed"
    z = sim.log()["z"]
    assert abs(z[-1] - 2.0) < 1e-3, z[-1]
    az = sim.log()["az"]
    assert np.all(np.abs(az[5:] - g) < 1e-3 * g)


def test_observation_holds_the_view_and_the_privileged_truth():
    sim = quadsim.Simulation("rotor_failure", ["duration=4"])
    obs = sim.observe()
    m = obs["measurement"]
    assert obs["time_s"] == 0.0 and obs["applied_wrench"] is None
    assert m["rotation_matrix"].shape == (3, 3)
    q = m["quaternion"]
    assert abs(np.linalg.norm(q) - 1) < 1e-12
    # The rotation matrix is the quaternion's (body to world).
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(r, m["rotation_matrix"], atol=1e-12)
    assert set(obs["privileged"]) == {"state", "faults"}
    assert np.all(obs["privileged"]["faults"]["rotor_effectiveness"] == 1.0)
    ctrl = sim.controller()
    # Rotor 1 fails at 3 s: its effectiveness reads 0 afterwards, in the privileged view only.
    sim.run(ctrl, steps=int(3.1 / sim.dt_s))
    obs = sim.observe()
    if obs is not None:
        eff = obs["privileged"]["faults"]["rotor_effectiveness"]
        assert eff[0] == 0.0 and np.all(eff[1:] == 1.0)
        assert "faults" not in obs["measurement"]


def _csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(header)}


@pytest.mark.parametrize("scenario", ["hover", "paper_sensor_fault", "rotor_failure"])
def test_a_builtin_controller_stepped_from_python_gives_the_log_of_quadsim_run(scenario, quadsim_bin, tmp_path):
    out = tmp_path / "run"
    subprocess.run([str(quadsim_bin), "run", scenario, "--no-plots", "--out", str(out), "--set", "duration=3"],
                   check=True, capture_output=True)
    cli = _csv_columns(out / "log.csv")
    sim = quadsim.Simulation(scenario, ["duration=3"])
    sim.run(sim.controller())
    py = sim.log()
    assert list(py) == list(cli)
    for name in cli:
        # The CSV holds shortest round-trip decimals: equal means bit-for-bit equal.
        assert np.array_equal(py[name], cli[name], equal_nan=True), name
    s = sim.summary()
    import json
    summary = json.loads((out / "summary.json").read_text())
    assert s["status"] == summary["status"]
    assert s["metrics"] == summary["metrics"]


class HoverFromProtocol:
    """The repository's external controller `assets/controllers/hover.py` flown in-process: the
    view is turned into the protocol's 27 step fields and its class is called directly."""

    def __init__(self, sim):
        import importlib.util

        spec = importlib.util.spec_from_file_location("hover_py", REPO / "assets/controllers/hover.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        self.ctrl = mod.Hover(sim.hello())
        self.telemetry_names = list(mod.Hover.telemetry)
        self.name = "hover.py"

    def update(self, view):
        m, r = view["measurement"], view["reference"]
        applied = view["applied_wrench"]
        s = [view["step"], view["time_s"], view["dt_s"], *m["position_m"], *m["velocity_m_s"], *m["euler_rad"],
             *m["gyro_rad_s"], *m["accel_m_s2"], *r["position_m"], r["yaw_rad"],
             0.0 if applied is None else 1.0, *(applied if applied is not None else [0.0] * 4)]
        u1, u2, u3, u4, roll_d, pitch_d = self.ctrl.step([float(x) for x in s])
        return {"wrench": [u1, u2, u3, u4], "telemetry": [roll_d, pitch_d]}


@pytest.mark.parametrize("urdf", ["x_quad.urdf", "cf2x.urdf"])
def test_a_python_controller_in_process_and_over_the_protocol_fly_the_same_trajectory(urdf):
    overrides = [f"airframe={URDF / urdf}", "duration=5", "reference.initial.position_m=[0.5, -0.3, 1.2]"]
    a = quadsim.Simulation("hover", overrides)
    a.run(HoverFromProtocol(a))
    script = REPO / "assets/controllers/hover.py"
    b = quadsim.Simulation("hover", overrides + ["controller.kind=external",
                                                 f'controller.external.command=["python3", "{script}"]'])
    b.run(b.controller())
    assert a.status == b.status == "completed"
    la, lb = a.log(), b.log()
    for name in ["x", "y", "z", "roll", "pitch", "yaw", "U1", "U2", "U3", "U4", "roll_d", "pitch_d"]:
        assert np.array_equal(la[name], lb[name]), name
    # It flew: the setpoint is reached.
    assert abs(la["x"][-1] - 0.5) < 0.1 and abs(la["z"][-1] - 1.2) < 0.1


def test_same_seed_same_observations_bit_for_bit():
    def trace(seed):
        sim = quadsim.Simulation("gust_rejection", ["duration=1", "sensors.gyro.noise_density=0.001"])
        sim.reset(seed=seed)
        sim.run(sim.controller())
        return sim.log()

    a, b, c = trace(7), trace(7), trace(8)
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    assert not np.array_equal(a["meas_p"], c["meas_p"])


def test_reset_options_set_the_initial_state_and_faults():
    sim = quadsim.Simulation("hover", ["duration=2"])
    obs = sim.reset(options={"initial.position_m": [1.0, 2.0, 3.0], "plant.rigid.start_at_hover_speed": True,
                             "faults.rotor": [{"rotor": 2, "start_s": 0.0,
                                               "effect": {"kind": "loss_of_effectiveness", "fraction": 0.5}}]})
    assert np.allclose(obs["privileged"]["state"]["position_m"], [1, 2, 3])
    sim.step(wrench=[sim.airframe["weight_n"], 0, 0, 0])
    eff = sim.observe()["privileged"]["faults"]["rotor_effectiveness"]
    assert eff[1] == 0.5


def test_summary_and_log_of_an_episode():
    sim = quadsim.Simulation("step_response")
    assert sim.summary()["status"] == "running"
    sim.run(sim.controller())
    s = sim.summary()
    assert s["status"] == "completed" and s["steps"] == sim.total_steps
    log = sim.log()
    info = {c["name"]: c["unit"] for c in sim.column_info()}
    assert info["x"] == "m" and info["p"] == "rad/s"
    assert set(log) == set(info)
    assert len(log["t"]) == sim.total_steps
    assert math.isclose(log["t"][1] - log["t"][0], sim.dt_s)
