"""Throughput of quadsim from Python: one world and the vector environment, both plants.

Cases (each a JSON line on stdout):

- `Simulation.step`: one world stepped from a Python loop, one control step per call, the
  hover wrench as a numpy array (what a controller written in Python does);
- `env.step`: `gymnasium.make("quadsim/Hover-v0")`, random actions, reset on episode end;
- `vector_env`: `gymnasium.make_vec("quadsim/Hover-v0", num_envs=N,
  vectorization_mode="vector_entry_point")`, random actions, autoreset, all cores.

With `--cameras N` (N > 0), the same `env.step` and `vector_env` cases on the rigid plant with
a forward camera (64x48, RGB + depth, 30 Hz: the issue's camera benchmark size) in the
observation, N worlds for the vector case; `real_time_factor` is simulated seconds per wall
second summed over the worlds (400 control steps a simulated second), episodes (5 s) reset
as they end, each reset opening its worlds' renderers anew.

Each is timed for about `--seconds` after a short warm-up; `control_steps_per_s` counts every
world's control steps (400 Hz control, 800 Hz physics on the `hover` scenario). `build_s` is
the time to build the environment, `rss_per_world_kb` the resident memory the worlds added
over the number of worlds, `process_s` the process's wall time so far (import included).

    python benches/python/steps.py [--seconds 3] [--worlds 1000] [--cameras 0]
"""

import argparse
import json
import os
import time

T0 = time.perf_counter()

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import quadsim  # noqa: E402


def rss_kb() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def timed(step, seconds: float, block: int = 100) -> tuple[int, float]:
    for _ in range(block):
        step()
    k, t = 0, time.perf_counter()
    while time.perf_counter() - t < seconds:
        for _ in range(block):
            step()
        k += block
    return k, time.perf_counter() - t


def report(case: str, plant: str, worlds: int, steps: int, dt: float, **extra) -> None:
    line = {"case": case, "plant": plant, "worlds": worlds, "control_steps_per_s": worlds * steps / dt,
            "process_s": time.perf_counter() - T0, **extra}
    print(json.dumps(line), flush=True)


def simulation_step(plant: str, seconds: float) -> None:
    sim = quadsim.Simulation("hover", [f"plant.kind={plant}", "duration=1e5", "plant.rigid.start_at_hover_speed=true"],
                             record=False)
    w = np.array([sim.airframe["weight_n"], 0.0, 0.0, 0.0])
    k, dt = timed(lambda: sim.step(wrench=w), seconds)
    report("Simulation.step", plant, 1, k, dt)


def timed_env(env, seconds: float) -> tuple[int, float]:
    """`env.step` with random actions, reset on episode end, timed."""
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (64,) + env.action_space.shape).astype(np.float32)
    i = [0]

    def step():
        i[0] += 1
        _, _, te, tr, _ = env.step(actions[i[0] % 64])
        if te or tr:
            env.reset()

    return timed(step, seconds)


def env_step(plant: str, seconds: float) -> None:
    k, dt = timed_env(gym.make("quadsim/Hover-v0", plant=plant), seconds)
    report("env.step", plant, 1, k, dt)


def vector_env(plant: str, n: int, seconds: float) -> None:
    before = rss_kb()
    t = time.perf_counter()
    venv = gym.make_vec("quadsim/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", plant=plant)
    venv.reset(seed=0)
    build_s = time.perf_counter() - t
    per_world = (rss_kb() - before) / n
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (8,) + venv.action_space.shape).astype(np.float32)
    i = [0]

    def step():
        i[0] += 1
        venv.step(actions[i[0] % 8])

    k, dt = timed(step, seconds, block=10)
    report("vector_env", plant, n, k, dt, threads=os.cpu_count(), build_s=build_s, rss_per_world_kb=per_world)
    venv.close()


#: The camera of the camera cases, as an override of the scenario's `sensors.camera`.
CAMERA = ('sensors.camera=[{name = "front", xyz_m = [0.08, 0.0, 0.0], width = 64, height = 48, fov_deg = 90.0, '
          'rate_hz = 30.0, outputs = ["rgb", "depth"], video = false}]')


def camera_cases(n: int, seconds: float) -> None:
    rng = np.random.default_rng(0)
    i = [0]
    t = time.perf_counter()
    env = gym.make("quadsim/Hover-v0", plant="rigid", overrides=[CAMERA])
    build_s = time.perf_counter() - t
    k, dt = timed_env(env, seconds)
    report("env.step+camera", "rigid", 1, k, dt, real_time_factor=k / dt / 400.0, build_s=build_s)
    env.close()
    t = time.perf_counter()
    venv = gym.make_vec("quadsim/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point", plant="rigid",
                        overrides=[CAMERA])
    venv.reset(seed=0)
    build_s = time.perf_counter() - t
    actions = rng.uniform(-0.2, 0.2, (8,) + venv.action_space.shape).astype(np.float32)

    def vstep():
        i[0] += 1
        venv.step(actions[i[0] % 8])

    k, dt = timed(vstep, seconds, block=10)
    report("vector_env+camera", "rigid", n, k, dt, real_time_factor=n * k / dt / 400.0, threads=os.cpu_count(),
           build_s=build_s)
    venv.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--worlds", type=int, nargs="+", default=[1000])
    ap.add_argument("--plants", nargs="+", default=["fast", "rigid"])
    ap.add_argument("--cameras", type=int, default=0, help="worlds of the vector case with a camera (0: none)")
    a = ap.parse_args()
    if a.cameras > 0:
        camera_cases(a.cameras, a.seconds)
        return
    for plant in a.plants:
        simulation_step(plant, a.seconds)
        env_step(plant, a.seconds)
        for n in a.worlds:
            vector_env(plant, n, a.seconds)


if __name__ == "__main__":
    main()
