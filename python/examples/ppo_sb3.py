"""PPO (stable-baselines3) on quadsim's Hover task, on the vector environment stepped in Rust.

Not run in CI (it needs PyTorch): `pip install stable-baselines3` into the venv that has
quadsim, then

    python python/examples/ppo_sb3.py [--envs 16] [--steps 1000000] [--plant fast]

The Gymnasium vector environment (`gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")`) is wrapped as a stable-baselines3 `VecEnv`; stable-baselines3 expects
its own autoreset convention (the next episode's first observation returned with the last
step, the final observation in `infos[i]["terminal_observation"]`), which the wrapper makes
from quadsim's NEXT_STEP autoreset by resetting finished worlds itself.

Checked 2026-12-24 with stable-baselines3 2.9.2 and PyTorch 2.16 (CPU) for 24,576 steps (it
runs, about 1,000 steps/s: PyTorch's update dominates); a full training run to a hovering
policy has not been made and is not claimed here.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import quadsim  # noqa: F401  (registers the environments)


def make_vec_env(num_envs: int, plant: str, action: str):
    from stable_baselines3.common.vec_env import VecEnv

    class QuadsimSb3(VecEnv):
        def __init__(self):
            self.worlds = quadsim.Worlds("hover", "hover", num_envs, overrides=[f"plant.kind={plant}"],
                                        action=action, episode_s=5.0, offset_m=0.5, tilt_rad=0.1, autoreset=False)
            single = gym.make("quadsim/Hover-v0", plant=plant, action=action)
            super().__init__(num_envs, single.observation_space, single.action_space)
            self._actions = None
            self._seed = 0

        def reset(self):
            obs = self.worlds.reset(self._seed)
            self._seed += num_envs
            return obs

        def step_async(self, actions):
            self._actions = np.clip(np.asarray(actions, np.float32), -1.0, 1.0)

        def step_wait(self):
            obs, reward, terminated, truncated = self.worlds.step(self._actions)
            infos = [{} for _ in range(num_envs)]
            done = terminated | truncated
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                self.worlds.reset_one(int(i), self._seed)
                self._seed += 1
                obs[i] = self.worlds.observations()[i]
            return obs, reward, done, infos

        def close(self):
            pass

        def get_attr(self, name, indices=None):
            return [getattr(self, name)] * num_envs

        def set_attr(self, name, value, indices=None):
            setattr(self, name, value)

        def env_method(self, name, *args, indices=None, **kw):
            return [getattr(self, name)(*args, **kw)] * num_envs

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * num_envs

        def seed(self, seed=None):
            self._seed = seed or 0
            return [self._seed + i for i in range(num_envs)]

    return QuadsimSb3()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", type=int, default=16)
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--plant", default="fast")
    ap.add_argument("--action", default="thrust_rates")
    a = ap.parse_args()
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    env = VecMonitor(make_vec_env(a.envs, a.plant, a.action))  # episode returns in the log
    model = PPO("MlpPolicy", env, n_steps=512, batch_size=2048, learning_rate=3e-4, gamma=0.995, verbose=1)
    model.learn(total_timesteps=a.steps)
    model.save("ppo_quadsim_hover")
    print("saved ppo_quadsim_hover.zip")


if __name__ == "__main__":
    main()
