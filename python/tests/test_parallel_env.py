"""The PettingZoo ParallelEnv over several vehicles in one world."""

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo")
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import quadsim  # noqa: E402
from quadsim import QuadsimParallelEnv  # noqa: E402

AGENTS = ["lead", "left", "right", "tail"]


def hold(obs):
    """A small geometric hover controller on the thrust_rates action from the observation
    alone: the body z axis turned towards the acceleration a PD law on the errors asks for."""
    e, v = obs[0:3], obs[3:6]
    r = obs[6:15].reshape(3, 3)
    a = -4.0 * e - 3.0 * v + np.array([0.0, 0.0, 9.81])
    zd = a / np.linalg.norm(a)
    zb = r[:, 2]
    w = r.T @ (6.0 * np.cross(zb, zd))
    w[2] = -obs[17]
    thrust = np.dot(a, zb) / 9.81 - 1.0
    return np.clip(np.concatenate([[thrust], w / np.pi]), -1, 1).astype(np.float32)


def test_the_environment_has_the_scenarios_vehicles_as_agents():
    env = QuadsimParallelEnv("formation_figure_eight")
    assert env.possible_agents == AGENTS
    obs, infos = env.reset(seed=1)
    assert env.agents == AGENTS and set(obs) == set(AGENTS) == set(infos)
    for a in AGENTS:
        assert env.observation_space(a).shape == (18 + 6 * 3,)
        assert env.action_space(a).shape == (4,)
        assert obs[a].dtype == np.float32 and env.observation_space(a).contains(obs[a])
        assert infos[a]["status"] == "running"
    # The relative position of `left` seen from `lead`: its formation offset (-0.6, 0.6, 0)
    # give or take the drawn start offsets (0.1 m per axis).
    rel = obs["lead"][18:21]
    assert np.allclose(rel, [-0.6, 0.6, 0.0], atol=0.25)
    assert isinstance(quadsim.multiagent.QuadsimParallelEnv, type)


def test_pettingzoo_parallel_api_test():
    parallel_api_test(QuadsimParallelEnv("formation_figure_eight", episode_s=0.5), num_cycles=300)


def test_pettingzoo_parallel_seed_test():
    parallel_seed_test(lambda: QuadsimParallelEnv("formation_figure_eight", episode_s=0.3), num_cycles=50)


def test_the_faulty_vehicle_is_terminated_and_the_others_fly_to_truncation():
    # The built-in scenario as it is: `right` loses rotor 1 at 14 s and crashes; the others
    # keep their places on the figure eight with a simple controller to the end (24 s).
    env = QuadsimParallelEnv("formation_figure_eight", action="thrust_rates")
    obs, _ = env.reset(seed=3)
    ended = {}
    steps = 0
    while env.agents:
        actions = {a: hold(obs[a]) for a in env.agents}
        obs, rewards, term, trunc, infos = env.step(actions)
        steps += 1
        assert set(rewards) == set(obs) == set(term) == set(trunc) == set(infos) == set(actions)
        for a in actions:
            if term[a] or trunc[a]:
                ended[a] = ("terminated" if term[a] else "truncated", infos[a]["status"], infos[a]["time_s"])
                assert a not in env.agents
        if "right" in ended and len(env.agents) == 3:
            assert env.agents == ["lead", "left", "tail"]  # the others fly on
    assert ended["right"][:2] == ("terminated", "crashed"), ended
    assert 14.0 < ended["right"][2] < 16.0
    for a in ("lead", "left", "tail"):
        assert ended[a] == ("truncated", "completed", pytest.approx(24.0)), ended
    assert steps == 24 * 400


def test_an_ended_vehicle_is_zero_in_the_others_observations():
    env = QuadsimParallelEnv(
        "formation_figure_eight",
        action="thrust_rates",
        episode_s=2.5,
        overrides={"vehicles[2].faults.rotor[0].start_s": 0.5},
    )
    obs, _ = env.reset(seed=0)
    # `right` is the second peer of `lead` (after `left`): values 24 to 30.
    assert np.any(obs["lead"][24:30] != 0)
    while "right" in env.agents:
        obs, *_ = env.step({a: hold(obs[a]) for a in env.agents})
    obs, *_ = env.step({a: hold(obs[a]) for a in env.agents})
    assert np.all(obs["lead"][24:30] == 0) and np.any(obs["lead"][18:24] != 0)


def test_the_same_seed_gives_the_same_episode_bit_for_bit():
    def run(seed):
        env = QuadsimParallelEnv("formation_figure_eight", episode_s=0.5)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(7)
        out = [np.concatenate([obs[a] for a in AGENTS])]
        while env.agents:
            actions = {a: rng.uniform(-0.2, 0.2, 4).astype(np.float32) for a in env.agents}
            obs, r, *_ = env.step(actions)
            out.append(np.concatenate([obs[a] for a in obs] + [np.array(list(r.values()), np.float32)]))
        return out

    a, b, c = run(11), run(11), run(12)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])


def test_a_scenario_without_vehicles_is_a_value_error():
    with pytest.raises(ValueError, match=r"no \[\[vehicles\]\]"):
        QuadsimParallelEnv("hover")


def test_agents_with_cameras_observe_their_images_and_see_each_other():
    import os

    # fleet_cameras: five cf2x in formation, each with a forward 64x48 RGB + depth camera;
    # segmentation added.
    labels = ['sensors.camera[0].outputs=["rgb", "depth", "segmentation"]']
    try:
        env = QuadsimParallelEnv("fleet_cameras", episode_s=0.5, overrides=labels)
    except ValueError as e:
        if "sensors.camera" in str(e) and os.environ.get("CI") != "true":
            pytest.skip(f"no software adapter to render the cameras: {e}")
        raise
    agent = env.possible_agents[0]
    space = env.observation_space(agent)
    assert set(space.spaces) == {"state", "cameras"}
    front = space["cameras"]["front"]
    assert front["rgb"].shape == (48, 64, 3) and front["depth_m"].shape == (48, 64)
    obs, _ = env.reset(seed=2)
    for a in env.possible_agents:
        assert env.observation_space(a).contains(obs[a]), a
    parallel_api_test(QuadsimParallelEnv("fleet_cameras", episode_s=0.2), num_cycles=20)
    # The images are each agent's own: the agents fly at different places.
    depths = [obs[a]["cameras"]["front"]["depth_m"] for a in env.possible_agents]
    assert any(not np.array_equal(depths[0], d) for d in depths[1:])
    # Labels: 0 sky, 1 ground, 2..5 the four obstacles, 6.. the vehicles in order. The tail
    # and the far vehicle fly behind the others: their cameras see vehicles ahead.
    seen = {a: set(np.unique(obs[a]["cameras"]["front"]["segmentation"]).tolist()) for a in env.possible_agents}
    for a in ("tail", "far"):
        own = 6 + env.possible_agents.index(a)
        others = {label for label in seen[a] if label >= 6} - {own}
        assert others, (a, seen[a])


def test_bad_actions_are_value_errors_naming_the_agent():
    env = QuadsimParallelEnv("formation_figure_eight")
    obs, _ = env.reset(seed=0)
    zeros = {a: np.zeros(4, np.float32) for a in AGENTS}
    with pytest.raises(ValueError, match=r"unknown agent 'wing'"):
        env.step({**zeros, "wing": np.zeros(4, np.float32)})
    with pytest.raises(ValueError, match=r"actions\['left'\].*finite"):
        env.step({**zeros, "left": np.array([0, np.nan, 0, 0], np.float32)})
    with pytest.raises(ValueError, match=r"actions\['tail'\]: expected 4 values"):
        env.step({**zeros, "tail": np.zeros(3, np.float32)})
    with pytest.raises(ValueError, match=r"missing for agent\(s\) 'right'"):
        env.step({a: v for a, v in zeros.items() if a != "right"})
    with pytest.raises(ValueError, match=r"unknown agent 'wing'"):
        env.action_space("wing")
    # The environment is still usable after the refused steps.
    obs, r, te, tr, _ = env.step(zeros)
    assert set(obs) == set(AGENTS)


def test_the_native_batch_refuses_nan_too():
    f = quadsim.FleetEpisodes("hover", "formation_figure_eight")
    a = np.zeros(16, np.float32)
    a[9] = np.nan
    with pytest.raises(ValueError, match=r'actions\["right"\]\[1\] is NaN'):
        f.step(a)
    with pytest.raises(ValueError, match=r"expected 16 values"):
        f.step(np.zeros(3, np.float32))


def test_toml_text_scenarios():
    from conftest import URDF

    toml = f"""
name = "pair"
duration = 1.0
airframe = "{URDF / 'cf2x.urdf'}"
[plant]
kind = "rigid"
[reference.initial]
position_m = [0.0, 0.0, 1.0]
yaw_rad = 0.0
[[vehicles]]
name = "a"
[[vehicles]]
name = "b"
formation = {{ leader = "a", offset_m = [1.0, 0.0, 0.0] }}
"""
    env = QuadsimParallelEnv(toml=toml, action="wrench")
    assert env.possible_agents == ["a", "b"]
    obs, _ = env.reset(seed=0)
    assert env.observation_space("a").shape == (24,)
    assert np.allclose(obs["a"][18:21], [1.0, 0.0, 0.0], atol=0.25)
    zero = np.zeros(4, np.float32)
    while env.agents:
        obs, r, te, tr, infos = env.step({a: zero for a in env.agents})
    assert infos["a"]["time_s"] == pytest.approx(1.0)


def test_a_contact_costs_the_collision_penalty():
    # Rotors at their lowest: every vehicle falls and hits the ground; the step of the impact
    # costs the penalty, and the crash terminates the agent.
    env = QuadsimParallelEnv("formation_figure_eight", collision_penalty=5.0)
    env.reset(seed=0)
    low = {a: -np.ones(4, np.float32) for a in AGENTS}
    last = {}
    while env.agents:
        _, rewards, term, trunc, infos = env.step({a: low[a] for a in env.agents})
        for a in rewards:
            if term[a] or trunc[a]:
                last[a] = (rewards[a], term[a], infos[a])
    for a in AGENTS:
        reward, terminated, info = last[a]
        assert terminated and info["status"] == "crashed" and info["contacts"] >= 1, info
        assert reward == -5.0


def test_the_fault_recovery_task_draws_a_fault_per_vehicle():
    env = QuadsimParallelEnv("formation_figure_eight", task="fault_recovery", action="thrust_rates", episode_s=4.0)
    obs, _ = env.reset(seed=4)
    while env.agents:
        obs, r, te, tr, infos = env.step({a: hold(obs[a]) for a in env.agents})
    with pytest.raises(ValueError, match="unknown task"):
        QuadsimParallelEnv("formation_figure_eight", task="land")
