"""The peer of benches/python/steps.py: crazyflow (JAX, batched, no contacts) on this CPU.

Two measurements per world count `n`, one Crazyflie per world, crazyflow's first-principles
dynamics at its default 500 Hz, one physics step per control step:

- `sim`: the bare `Sim` with its attitude controller, the command sent from Python each step;
- `vector_env`: its Gymnasium vector environment `DroneReachPos-v0` (observations, rewards,
  autoreset), random actions, `env.step` from Python.

Prints one JSON line each: control steps per second (worlds x steps / wall time of the loop,
after a warm-up that JIT compiles the step) and the process's wall time so far. Run in a venv
with `pip install crazyflow` (JAX on the CPU).
"""

import json
import sys
import time

T0 = time.perf_counter()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from crazyflow.control import Control  # noqa: E402
from crazyflow.sim import Sim  # noqa: E402


def version() -> str:
    from importlib.metadata import version

    return f"crazyflow {version('crazyflow')}, jax {version('jax')}"


def timed(step, seconds: float, sync) -> tuple[int, float]:
    """Calls `step` in blocks of 50 for about `seconds`; the count and the wall time, s."""
    for _ in range(20):  # JIT compile and warm up
        step()
    sync()
    k = 0
    t = time.perf_counter()
    while time.perf_counter() - t < seconds:
        for _ in range(50):
            step()
        sync()
        k += 50
    return k, time.perf_counter() - t


def bench_env(n: int, seconds: float) -> dict:
    import gymnasium
    import numpy as np
    import crazyflow  # noqa: F401  (registers the environments)
    from crazyflow.dynamics import Dynamics

    env = gymnasium.make_vec("DroneReachPos-v0", num_envs=n, dynamics=Dynamics.first_principles)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32) for _ in range(8)]
    i = [0]
    last = [None]

    def step():
        i[0] += 1
        last[0] = env.step(actions[i[0] % 8])

    k, dt = timed(step, seconds, lambda: jax.block_until_ready(last[0][0]))
    return {"sim": version(), "what": "vector_env DroneReachPos-v0", "worlds": n,
            "control_steps_per_s": n * k / dt, "process_s": time.perf_counter() - T0}


def bench(n: int, seconds: float) -> dict:
    sim = Sim(n_worlds=n, control=Control.attitude)
    sim.reset()
    ticks = sim.freq // sim.control_freq
    # Hover thrust for the attitude interface: [roll, pitch, yaw, collective thrust N].
    mass = float(sim.data.params.mass.reshape(-1)[0])
    cmd = jnp.zeros((n, 1, 4)).at[..., 3].set(mass * 9.81)

    def step():
        sim.attitude_control(cmd)
        sim.step(ticks)

    k, dt = timed(step, seconds, lambda: jax.block_until_ready(sim.data))
    return {
        "sim": version(),
        "what": "sim, attitude control",
        "worlds": n,
        "control_hz": sim.control_freq,
        "physics_hz": sim.freq,
        "control_steps_per_s": n * k / dt,
        "process_s": time.perf_counter() - T0,
    }


if __name__ == "__main__":
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
    for n in [int(a) for a in sys.argv[2:]] or [1, 1000]:
        print(json.dumps(bench(n, seconds)), flush=True)
        print(json.dumps(bench_env(n, seconds)), flush=True)
