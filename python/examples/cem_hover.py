"""Learn to hover from an offset with the cross-entropy method, numpy only.

A linear policy a = tanh(W obs + b) flies ``quadsim/Hover-v0``'s task (collective thrust and
body rates) from random start offsets; every candidate of a generation is flown on the same
start states in one batch of Rust worlds (``quadsim.Worlds``), the best fifth are kept, and the
sampling distribution moves towards them. With the defaults (10 generations of 32, 3-second
episodes at 400 Hz, the rigid plant) it lifts the mean return on start states it was not
trained on from 658 (the zero policy: hover thrust, no rate command; it drifts out of the box
on its initial tilt) to 956 of 1200 possible, in about 3 s on 2 cores (measured 2026-12-24;
python/tests/test_learning.py asserts the gain).

    python python/examples/cem_hover.py [--generations 10] [--population 32] [--plant fast]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import quadsim

OBS, ACT = 18, 4


def features(obs: np.ndarray) -> np.ndarray:
    """The observation with the identity taken off its rotation matrix (entries 6, 10, 14), so
    that a level vehicle at the setpoint reads all zeros and the zero policy is hover."""
    f = obs.copy()
    f[:, [6, 10, 14]] -= 1.0
    return f


def evaluate(worlds: quadsim.Worlds, params: np.ndarray, episodes: int, seed: int, steps: int) -> np.ndarray:
    """Mean return of each parameter vector (rows of ``params``) over ``episodes`` starts."""
    pop = params.shape[0]
    w = params[:, : OBS * ACT].reshape(pop, ACT, OBS)
    b = params[:, OBS * ACT :]
    # World k flies candidate k // episodes on start k % episodes: every candidate sees the
    # same start states (common random numbers).
    seeds = [seed + (k % episodes) for k in range(pop * episodes)]
    for k, s in enumerate(seeds):
        worlds.reset_one(k, s)
    obs = features(worlds.observations())
    total = np.zeros(pop * episodes)
    alive = np.ones(pop * episodes, dtype=bool)
    wk = np.repeat(w, episodes, axis=0)
    bk = np.repeat(b, episodes, axis=0)
    for _ in range(steps):
        act = np.tanh(np.einsum("kij,kj->ki", wk, obs) + bk).astype(np.float32)
        obs, reward, terminated, truncated = worlds.step(act)
        obs = features(obs)
        total += reward * alive
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
    return total.reshape(pop, episodes).mean(axis=1)


def train(generations: int = 10, population: int = 32, episodes: int = 2, seed: int = 0,
          plant: str | None = None, episode_s: float = 3.0, init_std: float = 0.3, log=print) -> list[float]:
    """Runs the cross-entropy method; returns the mean return of each generation's mean policy
    (the zero policy) and of the trained one, on the same fresh start states."""
    overrides = [f"plant.kind={plant}"] if plant else []
    worlds = quadsim.Worlds("hover", "hover", population * episodes, overrides=overrides,
                            action="thrust_rates", episode_s=episode_s, offset_m=0.5, tilt_rad=0.1,
                            autoreset=False)
    steps = int(round(episode_s * 400))
    rng = np.random.default_rng(seed)
    dim = OBS * ACT + ACT
    mean, std = np.zeros(dim), np.full(dim, init_std)
    n_elite = max(2, population // 5)
    history = []
    def score(m):
        # The mean policy on `population` fresh start states (none of them trained on).
        return float(evaluate(worlds, np.repeat(m[None], population, axis=0), episodes, 10_000, steps).mean())

    history = [score(mean)]
    log(f"zero policy: return {history[0]:7.1f} (of {steps} possible)")
    for g in range(generations):
        cand = mean + std * rng.standard_normal((population, dim))
        cand[0] = mean
        returns = evaluate(worlds, cand, episodes, seed + 100 * g, steps)
        elite = cand[np.argsort(returns)[-n_elite:]]
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.01
        log(f"generation {g + 1:2d}: elite return {returns[np.argsort(returns)[-n_elite:]].mean():7.1f}")
    history.append(score(mean))
    log(f"trained policy: return {history[-1]:7.1f}")
    return history


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--population", type=int, default=32)
    ap.add_argument("--plant", default=None, help="plant kind (default: the scenario's, rigid)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    t = time.perf_counter()
    h = train(a.generations, a.population, seed=a.seed, plant=a.plant)
    print(f"return {h[0]:.1f} -> {h[-1]:.1f} in {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
