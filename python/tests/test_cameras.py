"""Onboard cameras (`[[sensors.camera]]`) in the observations: the frames a controller sees,
as numpy arrays, rendered by the software adapter at the camera's rate.

A hover facing a wall whose near face is 2.8 m ahead of the camera's eye: the depth at the
image's centre is that distance, the segmentation labels the wall there, and a new frame comes
at every k / rate_hz. Without Mesa's lavapipe the scenario is refused (RuntimeError naming the
cameras); these tests skip then, and fail under CI=true.
"""

import os

import numpy as np
import pytest

import quadsim
from conftest import URDF

RATE_HZ = 20.0


def wall_toml(duration_s: float) -> str:
    return f"""
name = "camera_wall"
duration = {duration_s}
airframe = "{URDF / 'x_quad.urdf'}"
[plant]
kind = "rigid"
[plant.rigid]
start_at_hover_speed = true
[initial]
position_m = [0.0, 0.0, 1.0]
[reference]
initial = {{ position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }}
[controller]
kind = "pid"
[world]
obstacles = [
    {{ name = "wall", shape = {{ kind = "box", size_m = [0.2, 4.0, 3.0] }}, position_m = [3.0, 0.0, 1.5] }},
]
[[sensors.camera]]
name = "front"
xyz_m = [0.1, 0.0, 0.0]
width = 64
height = 48
fov_deg = 60.0
rate_hz = {RATE_HZ}
[[sensors.camera]]
name = "down"
rpy_deg = [0.0, 90.0, 0.0]
width = 32
height = 16
fov_deg = 90.0
rate_hz = 10.0
outputs = ["depth"]
video = false
"""


def rendering(make):
    """`make()`, skipped when the machine cannot render the cameras (failing under CI=true)."""
    try:
        return make()
    except RuntimeError as e:
        if "sensors.camera" in str(e) and os.environ.get("CI") != "true":
            pytest.skip(f"no software adapter to render the cameras: {e}")
        raise


def simulation(duration_s: float) -> quadsim.Simulation:
    return rendering(lambda: quadsim.Simulation(toml=wall_toml(duration_s)))


def centre(img: np.ndarray) -> float:
    h, w = img.shape[:2]
    return float(img[h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1].astype(np.float32).sum(dtype=np.float32) / np.float32(4))


def test_the_observation_holds_each_camera_frame_as_arrays_that_see_the_wall():
    sim = simulation(0.5)
    obs = sim.observe()
    cams = obs["cameras"]
    assert list(cams) == ["front", "down"]
    f = cams["front"]
    assert (f["index"], f["time_s"], f["width"], f["height"]) == (1, 0.0, 64, 48)
    assert f["rgb"].shape == (48, 64, 3) and f["rgb"].dtype == np.uint8
    assert f["depth_m"].shape == (48, 64) and f["depth_m"].dtype == np.float32
    assert f["segmentation"].shape == (48, 64) and f["segmentation"].dtype == np.uint16
    # The wall's near face (x = 2.9 m) is 2.8 m from the eye (0.1 m ahead): the hover starts
    # level, so to the depth buffer's precision.
    assert abs(centre(f["depth_m"]) - 2.8) < 0.01
    # Labels: 0 sky, 1 ground, 2 the first obstacle (the wall).
    assert f["segmentation"][24, 32] == 2
    # fx = (W/2) / tan(fov/2), the principal point at the image's centre.
    fx = 32.0 / np.tan(np.radians(30.0))
    np.testing.assert_allclose(f["intrinsics_px"], [fx, fx, 31.5, 23.5], rtol=1e-12)
    np.testing.assert_array_equal(f["mount_xyz_m"], [0.1, 0.0, 0.0])
    # The downward camera records depth only: 1 m to the ground under the hover.
    d = cams["down"]
    assert set(d) >= {"depth_m"} and "rgb" not in d and "segmentation" not in d
    assert d["depth_m"].shape == (16, 32)
    assert abs(centre(d["depth_m"]) - 1.0) < 0.02
    # A reset (its renderers reused) starts the frames again: the same first images.
    first = {name: {k: np.copy(v) for k, v in cam.items()} for name, cam in cams.items()}
    sim.step(wrench=[sim.airframe["weight_n"], 0, 0, 0], steps=100)
    assert sim.observe()["cameras"]["front"]["index"] > 1
    again = sim.reset()["cameras"]
    for name, cam in first.items():
        for k, v in cam.items():
            np.testing.assert_array_equal(again[name][k], v, err_msg=f"{name}.{k}")


def test_new_frames_come_at_the_camera_rate_and_a_python_controller_sees_them():
    sim = simulation(1.0)
    seen = {}

    af = sim.airframe
    weight_n = af["mass_kg"] * af["gravity_m_s2"]

    class Recorder:
        # Holds the hover wrench (the rigid plant starts level at hover speed, nothing pushes).
        name = "recorder"

        def update(self, view):
            f = view["cameras"]["front"]
            if f["index"] not in seen:
                # A new frame is of this instant.
                assert f["time_s"] == view["time_s"]
                seen[f["index"]] = (f["time_s"], centre(f["depth_m"]))
            return [weight_n, 0.0, 0.0, 0.0]

    sim.run(Recorder())
    assert sim.status == "completed", sim.reason
    # Frames at 0, 0.05, ..., 0.95 s, each at the first control instant at or after k / 20 s.
    dt = sim.dt_s
    assert sorted(seen) == list(range(1, 21))
    for k, (t, depth) in seen.items():
        assert (k - 1) / RATE_HZ - 1e-9 <= t < (k - 1) / RATE_HZ + dt
        assert abs(depth - 2.8) < 0.03, (k, depth)


def test_a_scenario_without_cameras_has_an_empty_camera_dict():
    sim = quadsim.Simulation("hover", ["duration=0.1"])
    assert sim.observe()["cameras"] == {}


def wall_env_file(tmp_path):
    p = tmp_path / "camera_wall.toml"
    p.write_text(wall_toml(5.0))
    return str(p)


def make_env(**kw):
    import gymnasium

    return rendering(lambda: gymnasium.make("quadsim/Hover-v0", **kw))


def test_a_gymnasium_env_on_a_camera_scenario_observes_the_images_in_a_dict_space(tmp_path):
    from gymnasium import spaces
    from gymnasium.utils.env_checker import check_env

    env = make_env(scenario=wall_env_file(tmp_path), offset_m=0.3, tilt_rad=0.05)
    space = env.observation_space
    assert isinstance(space, spaces.Dict)
    assert space["state"].shape == (18,)
    front = space["cameras"]["front"]
    assert (front["rgb"].shape, front["rgb"].dtype) == ((48, 64, 3), np.uint8)
    assert (front["depth_m"].shape, front["depth_m"].dtype) == ((48, 64), np.float32)
    assert (front["segmentation"].shape, front["segmentation"].dtype) == ((48, 64), np.uint16)
    assert list(space["cameras"]["down"].spaces) == ["depth_m"]
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert space.contains(obs)
    for _ in range(50):
        obs, *_ = env.step(np.zeros(4, np.float32))
    # The start offset moved the vehicle along x (the setpoint is x = 0, so the position error
    # is x): the wall's face (x = 2.9 m) is 2.8 m - x from the eye; the 0.05 rad tilt lengthens
    # the optical axis's path by under 1/cos(0.05) - 1 = 0.13 %.
    x = float(obs["state"][0])
    depth = centre(obs["cameras"]["front"]["depth_m"])
    assert abs(depth - (2.8 - x)) < 0.02, (x, depth)
    assert obs["cameras"]["front"]["segmentation"][24, 32] == 2


def test_a_vector_env_stacks_each_world_camera_frames(tmp_path):
    import gymnasium

    envs = rendering(lambda: gymnasium.make_vec(
        "quadsim/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point",
        scenario=wall_env_file(tmp_path), offset_m=0.4, tilt_rad=0.0, threads=2,
    ))
    obs, _ = envs.reset(seed=11)
    depth = obs["cameras"]["front"]["depth_m"]
    assert depth.shape == (3, 48, 64) and obs["state"].shape == (3, 18)
    assert obs["cameras"]["front"]["rgb"].shape == (3, 48, 64, 3)
    # Each world's image is its own: at the start, level, the depth ahead is 2.8 m - x.
    xs = obs["state"][:, 0]
    assert len(set(np.round(xs, 6))) == 3, xs
    for i in range(3):
        assert abs(centre(depth[i]) - (2.8 - xs[i])) < 0.01, (i, xs[i], centre(depth[i]))
    obs, *_ = envs.step(np.zeros((3, 4), np.float32))
    assert envs.observation_space.contains(obs)


def test_a_reset_with_the_same_seed_shows_the_same_images_as_a_fresh_env(tmp_path):
    # The second episode reuses the first one's renderers (restarted, not reopened): its
    # images equal those of a new environment's first episode, to the bit.
    path = wall_env_file(tmp_path)
    env = make_env(scenario=path, offset_m=0.3, tilt_rad=0.05)

    def episode():
        obs, _ = env.reset(seed=5)
        frames = [obs["cameras"]]
        for _ in range(40):
            obs, *_ = env.step(np.full(4, 0.05, np.float32))
            frames.append(obs["cameras"])
        return frames

    first, second = episode(), episode()
    env = make_env(scenario=path, offset_m=0.3, tilt_rad=0.05)
    fresh = episode()
    for a, b, c in zip(first, second, fresh):
        for cam in a:
            for o in a[cam]:
                np.testing.assert_array_equal(a[cam][o], b[cam][o])
                np.testing.assert_array_equal(a[cam][o], c[cam][o])
