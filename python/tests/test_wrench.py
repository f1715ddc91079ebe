"""quadsim.held_wrench: the rigid plant's force model at given rotor speeds and airspeed."""

import math

import pytest

import quadsim
from conftest import URDF


def cf2x(*extra):
    return [f"airframe={URDF / 'cf2x.urdf'}", "plant.kind=rigid", *extra]


def hover_speed(mass_kg, kf, n=4, g=9.81):
    return math.sqrt(mass_kg * g / (n * kf))


def test_hover_speeds_carry_the_weight_and_rotor_drag_opposes_the_airspeed():
    sim = quadsim.Simulation("hover", cf2x())
    af = sim.airframe
    kf = af["thrust_coeff_n_s2"]
    w = hover_speed(af["mass_kg"], kf)
    f, m = quadsim.held_wrench([w] * 4, [0, 0, 0], [0, 0, 0], "hover", cf2x())
    assert abs(f[2] - af["weight_n"]) < 1e-12 * af["weight_n"]
    assert max(abs(x) for x in m) < 1e-15
    # gym-pybullet-drones' cf2x: drag_coeff_xy = 9.1785e-7 kg/rad, per hub -k_d w v.
    f, _ = quadsim.held_wrench([w] * 4, [0, 0, 0], [3.0, 0, 0], "hover", cf2x())
    assert f[0] == pytest.approx(-9.1785e-7 * 4 * w * 3.0, rel=1e-12)
    # Switched off in the scenario: no force across.
    f, _ = quadsim.held_wrench([w] * 4, [0, 0, 0], [3.0, 0, 0], "hover",
                               cf2x("plant.rigid.aero.rotor_drag_kg_rad=0.0"))
    assert f[0] == 0.0


def test_ground_effect_near_the_floor():
    sim = quadsim.Simulation("hover", cf2x())
    w = hover_speed(sim.airframe["mass_kg"], sim.airframe["thrust_coeff_n_s2"])
    far, _ = quadsim.held_wrench([w] * 4, [0, 0, 0], [0, 0, 0], "hover", cf2x(), height_m=100.0)
    near, _ = quadsim.held_wrench([w] * 4, [0, 0, 0], [0, 0, 0], "hover", cf2x(), height_m=0.1)
    # gym-pybullet-drones' fit: 1 + 11.36859 (R / 4 h)^2, R = 23.1348 mm.
    assert near[2] / far[2] == pytest.approx(1 + 11.36859 * (0.0231348 / 0.4) ** 2, rel=1e-6)


@pytest.mark.parametrize("bad, match", [
    (dict(rotor_speeds=[1.0, 2.0]), "rotor_speeds"),
    (dict(body_rate=[0, float("nan"), 0]), "body_rate"),
    (dict(v_air_body=[0, 0]), "v_air_body"),
])
def test_bad_input_is_a_value_error_naming_the_argument(bad, match):
    args = dict(rotor_speeds=[100.0] * 4, body_rate=[0, 0, 0], v_air_body=[0, 0, 0])
    args.update(bad)
    with pytest.raises(ValueError, match=match):
        quadsim.held_wrench(args["rotor_speeds"], args["body_rate"], args["v_air_body"], "hover", cf2x())


def test_a_scenario_without_an_airframe_is_refused():
    with pytest.raises(ValueError, match="airframe"):
        quadsim.held_wrench([100.0] * 4, [0, 0, 0], [0, 0, 0], toml="duration = 1.0\n")
