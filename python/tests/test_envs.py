"""The Gymnasium environments and their vector form."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadsim  # noqa: F401  (registers the environments)
from conftest import URDF

IDS = ["quadsim/Hover-v0", "quadsim/Waypoints-v0", "quadsim/FaultRecovery-v0"]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("action", ["rotor_speeds", "wrench", "thrust_rates"])
def test_check_env(env_id, action):
    env = gym.make(env_id, action=action)
    with warnings.catch_warnings():
        # Observations are unbounded (a position error can be anything): Box(-inf, inf).
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode_bit_for_bit(env_id):
    def episode(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(300):
            obs, r, te, tr, _ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32))
            out.append(np.append(obs, r))
            if te or tr:
                break
        return out

    a, b, c = episode(3), episode(3), episode(4)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("urdf", ["x_quad.urdf", "cf2x.urdf", "hex.urdf"])
def test_zero_action_is_hover_on_every_airframe(urdf):
    # Action 0 is the hover point of the airframe it flies: started level at the setpoint, the
    # vehicle stays within a few centimetres for a second (no controller: only the hover speed).
    env = gym.make("quadsim/Hover-v0", airframe=str(URDF / urdf), offset_m=0.0, tilt_rad=0.0)
    obs, _ = env.reset(seed=0)
    for _ in range(400):
        obs, r, te, tr, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not (te or tr), info
    assert np.linalg.norm(obs[:3]) < 0.05, obs[:3]
    assert env.action_space.shape == ((6,) if urdf == "hex.urdf" else (4,))


def test_leaving_the_box_terminates_and_time_up_truncates():
    env = gym.make("quadsim/Hover-v0", action="wrench", episode_s=1.0, offset_m=0.0, tilt_rad=0.0)
    env.reset(seed=0)
    # Full thrust: up and out of the 2 m box.
    for k in range(400):
        obs, r, te, tr, info = env.step(np.array([1, 0, 0, 0], np.float32))
        if te or tr:
            break
    assert te and not tr and info["status"] == "interrupted", info
    env.reset(seed=0)
    for k in range(400):
        obs, r, te, tr, info = env.step(np.zeros(4, np.float32))
    assert tr and not te and info["status"] == "completed" and info["time_s"] == pytest.approx(1.0)


def test_a_collision_ends_a_waypoints_episode():
    env = gym.make("quadsim/Waypoints-v0", action="wrench", box_m=50.0)
    env.reset(seed=0)
    # Pitch forward hard at full thrust: into the pillars or the ground.
    for _ in range(4000):
        obs, r, te, tr, info = env.step(np.array([0.3, 0.0, 0.05, 0.0], np.float32))
        if te or tr:
            break
    assert te and info["status"] == "crashed", info


def test_vector_env_steps_worlds_with_next_step_autoreset():
    n = 8
    venv = gym.make_vec("quadsim/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", episode_s=0.1)
    obs, _ = venv.reset(seed=11)
    assert obs.shape == (n, 18) and obs.dtype == np.float32
    single = gym.make("quadsim/Hover-v0", episode_s=0.1)
    o, _ = single.reset(seed=13)
    # World i of the vector is seeded with seed + i, as the single environment with that seed.
    assert np.array_equal(o, obs[2])
    zeros = np.zeros((n, 4), np.float32)
    steps = 40  # 0.1 s at 400 Hz
    for _ in range(steps):
        obs, r, te, tr, _ = venv.step(zeros)
    assert tr.all() and not te.any()
    # The next step resets (reward 0, flags false) and returns the new episodes' first
    # observations.
    obs, r, te, tr, _ = venv.step(zeros)
    assert not tr.any() and np.all(r == 0.0)


def test_vector_env_results_do_not_depend_on_the_thread_count():
    def run(threads):
        w = quadsim.Worlds("fault_recovery", "hover", 6, seed=2, threads=threads, action="wrench", episode_s=0.5)
        rng = np.random.default_rng(1)
        out = []
        for _ in range(300):
            out.append(w.step(rng.uniform(-0.1, 0.1, (6, 4)).astype(np.float32)))
        return out

    a, b = run(1), run(2)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            assert np.array_equal(u, v)


@pytest.mark.parametrize("env_id", ["quadsim/Hover-v0", "quadsim/FaultRecovery-v0"])
def test_the_fast_plant_flies_the_same_episode_as_the_rigid_plant(env_id):
    # The contact-free plant is the rigid plant's force model without rapier: until something
    # touches, the two agree to rounding (bound: a millimetre, and 1e-3 on the rotation
    # matrix's entries, about 0.06 deg). Random actions may put the vehicle on the ground:
    # there the rigid episode ends crashed and the fast vehicle falls on through z = 0.
    def episode(plant):
        env = gym.make(env_id, plant=plant, episode_s=2.0)
        obs, _ = env.reset(seed=5)
        out = [obs]
        rng = np.random.default_rng(2)
        while True:
            obs, r, te, tr, info = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape).astype(np.float32))
            out.append(obs)
            if te or tr:
                return np.array(out), info["status"]

    rigid, status_r = episode("rigid")
    fast, status_f = episode("fast")
    n = min(len(rigid), len(fast))
    if status_r == "crashed":
        n -= 1  # the contact step itself
    else:
        assert rigid.shape == fast.shape and status_r == status_f
    assert n > 100 and status_f != "crashed"
    assert np.abs(rigid[:n, :3] - fast[:n, :3]).max() < 1e-3  # position error, m
    assert np.abs(rigid[:n, 6:15] - fast[:n, 6:15]).max() < 1e-3  # rotation matrix entries


def test_the_waypoints_task_refuses_the_fast_plant():
    with pytest.raises(ValueError, match=r"waypoints.toml: key `world.obstacles`: the fast plant"):
        gym.make("quadsim/Waypoints-v0", plant="fast").reset(seed=0)
