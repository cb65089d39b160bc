"""Gymnasium environments of scope's robots, following the MuJoCo v5 environments' conventions.

    import gymnasium as gym, scope    # `import scope` registers them (with gymnasium installed)
    env = gym.make("scope/Mantis-v0")                 # or "scope/Quadruped-v0", or xml_file=...
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    vec = gym.make_vec("scope/Mantis-v0", num_envs=16, vectorization_mode="vector_entry_point")

- **step**: one 32 ms control step of the paper's control loop (CPG targets, rate and joint
  limits, the servo, MuJoCo), with the action as the gait parameters in force from that step.
- **action**: 3 per motor in [-1, 1] (values outside are clipped): phase = pi*a, amplitude =
  a times half the joint's control range, offset = the range's middle + a times its half; so
  0 is the stand gait (every joint at the middle of its range, still).
- **observation**: ``obs="scope"`` (default) the config's policy inputs, SCOPE's 54 DCT
  coefficients of the pose history; ``obs="raw"`` the whole pose history (6 x 450 for the
  Mantis). The pose history gets a frame once per control cycle (98 steps), as in the paper;
  ``info["frame"]`` says when.
- **reward**: the step's progress: the change of the distance from the episode's start, so an
  episode's return is the trial's fitness (the distance walked).
- **episode**: one reset-mode trial: terminated when the body tips over (or the simulator
  stops a blow-up, ``info["fault"]``), truncated after ``trial_steps`` (470: 15 s).
- ``reset(seed=s)`` rebuilds the robot with run seed ``s`` (sensor noise, random pushes):
  the same seed and actions give the same episode, bit for bit.
- ``info`` keys, always present: ``distance_m`` (float), ``step`` (int), ``frame`` (bool),
  ``fault`` (str, empty when none); the vector form has each as an array (``fault`` an
  object array of str) and ``autoreset``.
- Gymnasium's order is enforced: a NaN or infinite action is a ``ValueError`` naming its
  index; ``step`` before ``reset``, or after the episode terminated or truncated, raises
  ``gymnasium.error.ResetNeeded`` (the vector form resets an ended robot itself, next step).
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
    from gymnasium.vector import VectorEnv
except ImportError as _e:  # pragma: no cover
    raise ImportError("scope.envs needs gymnasium: pip install 'gymnasium>=1.0'") from _e

from . import Config, _args, _scope


def _config(model: Optional[str], xml_file: Optional[str], config: Optional[Config], overrides: Optional[dict]) -> Config:
    cfg = config if config is not None else Config.preset("paper")
    sim: Dict[str, Any] = {}
    if xml_file is not None:
        sim["model"] = str(xml_file)
    elif model is not None:
        sim["model"] = model
    cfg = cfg.with_overrides({"sim": sim}) if sim else cfg
    return cfg.with_overrides(overrides) if overrides else cfg


class MantisEnv(gym.Env):
    """One of scope's robots as a Gymnasium environment (see the module docs)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        obs: str = "scope",
        model: Optional[str] = None,
        xml_file: Optional[str] = None,
        config: Optional[Config] = None,
        overrides: Optional[dict] = None,
        render_mode: Optional[str] = None,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}: scope's environments do not render (use `scope replay`)")
        self.config = _config(model, xml_file, config, overrides)
        self._obs_kind = obs
        self._env = _scope.Env(self.config._c, obs, 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self._env.obs_len,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._env.action_len,), dtype=np.float64)
        self.max_steps = self._env.max_steps

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        seed = _args.seed("seed", seed)
        super().reset(seed=seed)
        obs = self._env.reset(seed)
        return obs, {"distance_m": 0.0, "step": 0, "frame": False, "fault": ""}

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        a = np.ascontiguousarray(np.asarray(action, dtype=np.float64).reshape(-1))
        try:
            obs, reward, terminated, truncated, info = self._env.step(a)
        except RuntimeError as e:  # before reset or after the end: Gymnasium's error for it
            raise gym.error.ResetNeeded(str(e)) from None
        return obs, float(reward), bool(terminated), bool(truncated), info


class MantisVectorEnv(VectorEnv):
    """``num_envs`` robots stepped together on Rust threads (the GIL released), with Gymnasium's
    next-step autoreset: the step after an episode ends resets that robot (its action ignored,
    though still checked) and returns its first observation with reward 0. Robot ``i`` uses
    seed ``seed + i``. ``info``: arrays ``distance_m``, ``step``, ``frame``, ``fault`` (object
    array of str, empty when none) and ``autoreset``."""

    metadata = {"render_modes": [], "autoreset_mode": getattr(gym.vector, "AutoresetMode", None) and gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        obs: str = "scope",
        model: Optional[str] = None,
        xml_file: Optional[str] = None,
        config: Optional[Config] = None,
        overrides: Optional[dict] = None,
        jobs: Optional[int] = None,
        render_mode: Optional[str] = None,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}: scope's environments do not render")
        self.config = _config(model, xml_file, config, overrides)
        num_envs = _args.integer("num_envs", num_envs, 1, 2**20, "1 to 2^20 robots")
        self._env = _scope.VecEnv(self.config._c, num_envs, obs, 0, _args.jobs(jobs))
        one = _scope.Env(self.config._c, obs, 0)
        self.num_envs = num_envs
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(one.obs_len,), dtype=np.float64)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(one.action_len,), dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        seed = _args.seed("seed", seed)
        if seed is not None:
            self._np_random, _ = gym.utils.seeding.np_random(seed)
        obs = self._env.reset(seed)
        return obs, {}

    def step(self, actions: Any):
        a = np.ascontiguousarray(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1))
        try:
            obs, reward, terminated, truncated, info = self._env.step(a)
        except RuntimeError as e:  # a step before the first reset
            raise gym.error.ResetNeeded(str(e)) from None
        info["fault"] = np.array(info["fault"], dtype=object)
        return obs, reward, terminated, truncated, info


def register_envs() -> None:
    """Registers ``scope/Mantis-v0`` and ``scope/Quadruped-v0`` (idempotent; importing scope or
    ``scope.envs`` calls it)."""
    for name, model in (("scope/Mantis-v0", "mantis"), ("scope/Quadruped-v0", "quadruped")):
        if name in gym.registry:
            continue
        gym.register(
            id=name,
            entry_point="scope.envs:MantisEnv",
            vector_entry_point="scope.envs:MantisVectorEnv",
            kwargs={"model": model},
            max_episode_steps=None,
        )


register_envs()
