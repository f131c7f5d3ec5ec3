"""``twmr/SlipTracking-v0``: track a figure-eight under wheel slip, the ground's friction drawn
anew each episode, so that a policy must handle varying slip.

- **Observation** (float32, 13): ``OBSERVATION_NAMES`` — the position error in the robot
  frame e_x, e_y (m) and the heading error e_theta (rad) of eq. (21); the robot's v (m/s) and
  omega (rad/s); the reference's v and omega; per wheel [right, left] the longitudinal slip
  velocity (m/s), the slip ratio (clipped to [-1, 1]) and the normal load (in units of 50 N).
- **Action** (float32, 2, in [-1, 1]): ``action_mode="velocity"`` (default) a body-velocity
  command (v, omega) = (a0 * V_MAX, a1 * OMEGA_MAX), run through the built-in velocity loop
  and torque limiter; ``"torque"`` wheel torques (right, left) = a * TORQUE_MAX (N*m), after
  the motors' limits only.
- **Step**: one control period, ``control_period`` s (0.02: 20 physics steps of 1 ms).
- **Reward** per step: -(W_POSITION (e_x^2 + e_y^2) + W_HEADING e_theta^2 + W_SLIP s +
  W_TORQUE |dtau|^2), s the number of wheels slipping at the step's end (0, 1 or 2: summed
  over an episode times the period, the slip time sampled at the control rate), dtau the change
  of the applied torques (N*m) since the last step.
- **Episode**: the scene's 10 s (truncated), or terminated early where the robot tips over,
  the state diverges, or the position error exceeds ``max_error`` (2 m). A terminated episode
  pays at once for the steps it leaves: W_POSITION max_error^2 per step left, as if it stayed
  at that error to the end (else ending early would pay better than tracking badly).
- **Friction**: ``ground.mu`` uniform in ``mu_range`` (0.05 to 1.0) per episode, from the
  environment's seeded generator.

``SlipTrackingVectorEnv(num_envs)`` steps many episodes at once in one Rapier world (the
batched worlds, ``twmr.SimBatch``), with Gymnasium's next-step autoreset.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from .actions import Torque, Velocity
from .data import slip_tracking_scene
from .overrides import Overrides, override_list
from .stepping import Sim, SimBatch

V_MAX = 2.0  # m/s
OMEGA_MAX = 4.0  # rad/s
TORQUE_MAX = 2.0  # N*m
LOAD_UNIT = 50.0  # N

W_POSITION = 1.0  # per m^2
W_HEADING = 0.1  # per rad^2
W_SLIP = 0.05  # per slipping wheel
W_TORQUE = 0.01  # per (N*m)^2

OBSERVATION_NAMES = (
    "e_x",
    "e_y",
    "e_theta",
    "v",
    "omega",
    "v_ref",
    "omega_ref",
    "slip_long_right",
    "slip_long_left",
    "slip_ratio_right",
    "slip_ratio_left",
    "load_right",
    "load_left",
)

#: The terminations of the simulator that end an episode as a failure.
FAILED = ("tipped_over", "diverged")


def features(obs) -> np.ndarray:
    """The environment's observation vector(s) of simulator observation(s)."""
    columns = [
        obs.e_x,
        obs.e_y,
        obs.e_theta,
        obs.v,
        obs.omega,
        obs.v_ref,
        obs.omega_ref,
        obs.slip_long[..., 0],
        obs.slip_long[..., 1],
        np.clip(obs.slip_ratio[..., 0], -1.0, 1.0),
        np.clip(obs.slip_ratio[..., 1], -1.0, 1.0),
        obs.normal_force[..., 0] / LOAD_UNIT,
        obs.normal_force[..., 1] / LOAD_UNIT,
    ]
    return np.stack(columns, axis=-1).astype(np.float32)


def reward(obs, previous_torque: np.ndarray) -> np.ndarray:
    """The reward(s) of the step that ended at ``obs``, with the torques of the step before."""
    position = obs.e_x**2 + obs.e_y**2
    heading = obs.e_theta**2
    slipping = obs.slipping.sum(axis=-1)
    torque_change = ((obs.torque - previous_torque) ** 2).sum(axis=-1)
    return -(
        W_POSITION * position
        + W_HEADING * heading
        + W_SLIP * slipping
        + W_TORQUE * torque_change
    )


def failure_penalty(t, duration, control_period, max_error):
    """What a terminated episode pays for the steps it leaves from ``t`` on: W_POSITION
    max_error^2 per control period up to ``duration``."""
    left = np.maximum(np.asarray(duration) - t, 0.0) / control_period
    return W_POSITION * max_error**2 * np.round(left)


def _spaces(action_mode: str) -> Tuple[spaces.Box, spaces.Box]:
    if action_mode not in ("velocity", "torque"):
        raise ValueError(f"action_mode {action_mode!r}: expected 'velocity' or 'torque'")
    observation = spaces.Box(-np.inf, np.inf, shape=(len(OBSERVATION_NAMES),), dtype=np.float32)
    action = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return observation, action


def scaled_action(action: np.ndarray, action_mode: str) -> np.ndarray:
    """Physical actions of normalised ones (clipped to [-1, 1]), shape (..., 2)."""
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    if action_mode == "velocity":
        return a * np.array([V_MAX, OMEGA_MAX])
    return a * TORQUE_MAX


def _steps(control_period: float, dt: float) -> int:
    n = round(control_period / dt)
    if n < 1 or not math.isclose(n * dt, control_period, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(
            f"control_period {control_period} s: expected a whole number of physics steps of {dt} s"
        )
    return n


@dataclass(frozen=True)
class Task:
    """What both environments are made of: the scene and its overrides, the friction range,
    the action mode, the control period and the error that ends an episode; with the scene's
    physics step count per action and its duration."""

    scene: str
    overrides: List[str]
    mu_range: Tuple[float, float]
    action_mode: str
    control_period: float
    max_error: float
    steps_per_action: int
    duration: float

    @staticmethod
    def of(scene, set, mu_range, action_mode, control_period, max_error) -> "Task":
        path = os.fspath(scene) if scene is not None else str(slip_tracking_scene())
        overrides = override_list(set)
        _spaces(action_mode)  # checks the mode
        resolved = Sim(path, overrides).scene
        return Task(
            scene=path,
            overrides=overrides,
            mu_range=(float(mu_range[0]), float(mu_range[1])),
            action_mode=action_mode,
            control_period=float(control_period),
            max_error=float(max_error),
            steps_per_action=_steps(control_period, resolved["physics"]["dt"]),
            duration=float(resolved["duration"]),
        )

    def draw_mu(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(*self.mu_range))

    def overrides_with(self, mu: float) -> List[str]:
        return self.overrides + [f"ground.mu={float(mu)!r}"]

    def command(self, action) -> Tuple[str, np.ndarray]:
        """The kind and physical values of normalised action(s)."""
        kind = "velocity" if self.action_mode == "velocity" else "torque"
        return kind, scaled_action(action, self.action_mode)

    def ends(self, obs, failed) -> Tuple[np.ndarray, np.ndarray]:
        """The position error and whether the episode(s) at ``obs`` terminate."""
        error = np.hypot(obs.e_x, obs.e_y)
        return error, np.asarray(failed) | (error > self.max_error)

    def penalty(self, t) -> np.ndarray:
        """What a terminated episode pays for the steps it leaves from ``t`` on."""
        return failure_penalty(t, self.duration, self.control_period, self.max_error)


class SlipTrackingEnv(gym.Env):
    """One episode at a time (``twmr.Sim``); see the module's documentation."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scene: Union[str, "os.PathLike[str]", None] = None,
        set: Overrides = None,
        mu_range: Tuple[float, float] = (0.05, 1.0),
        action_mode: str = "velocity",
        control_period: float = 0.02,
        max_error: float = 2.0,
    ):
        self.task = Task.of(scene, set, mu_range, action_mode, control_period, max_error)
        self.observation_space, self.action_space = _spaces(action_mode)
        self.sim: Optional[Sim] = None
        self.mu = float("nan")
        self._torque = np.zeros(2)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        super().reset(seed=seed)
        self.mu = self.task.draw_mu(self.np_random)
        if options and "mu" in options:
            self.mu = float(options["mu"])
        self.sim = Sim(self.task.scene, self.task.overrides_with(self.mu))
        obs = self.sim.observation
        self._torque = np.zeros(2)
        return features(obs), {"mu": self.mu, "t": float(obs.t)}

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("SlipTrackingEnv.step before reset")
        kind, (a, b) = self.task.command(action)
        command = Velocity(a, b) if kind == "velocity" else Torque(a, b)
        obs = self.sim.step(command, n=self.task.steps_per_action)
        r = float(reward(obs, self._torque))
        self._torque = np.array(obs.torque)
        status = self.sim.status
        error, terminated = self.task.ends(obs, status is not None and status[0] in FAILED)
        terminated = bool(terminated)
        truncated = bool(status is not None and not terminated)
        if terminated:
            r -= float(self.task.penalty(obs.t))
        info = {"mu": self.mu, "t": float(obs.t), "position_error": float(error)}
        return features(obs), r, terminated, truncated, info


class SlipTrackingVectorEnv(VectorEnv):
    """``num_envs`` episodes stepped at once in one Rapier world (``twmr.SimBatch``), with
    Gymnasium's next-step autoreset: the step after an episode ends resets that sub-environment
    (its action ignored, reward 0) with a new friction drawn."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        scene: Union[str, "os.PathLike[str]", None] = None,
        set: Overrides = None,
        mu_range: Tuple[float, float] = (0.05, 1.0),
        action_mode: str = "velocity",
        control_period: float = 0.02,
        max_error: float = 2.0,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs {num_envs}: expected at least 1")
        self.num_envs = num_envs
        self.task = Task.of(scene, set, mu_range, action_mode, control_period, max_error)
        self.single_observation_space, self.single_action_space = _spaces(action_mode)
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, num_envs
        )
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.batch: Optional[SimBatch] = None
        self.mu = np.full(num_envs, np.nan)
        self._torque = np.zeros((num_envs, 2))
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._np_random = None

    @property
    def steps_per_action(self) -> int:
        return self.task.steps_per_action

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        if seed is not None or self._np_random is None:
            self._np_random, _ = gym.utils.seeding.np_random(seed)
        self.mu = np.array([self.task.draw_mu(self.np_random) for _ in range(self.num_envs)])
        self.batch = SimBatch([(self.task.scene, self.task.overrides_with(m)) for m in self.mu])
        obs = self.batch.observations
        self._torque = np.zeros((self.num_envs, 2))
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        return features(obs), {"mu": self.mu.copy()}

    def step(self, actions):
        if self.batch is None:
            raise RuntimeError("SlipTrackingVectorEnv.step before reset")
        kind, values = self.task.command(np.asarray(actions).reshape(self.num_envs, 2))
        obs = self.batch.step(values, kind=kind, n=self.task.steps_per_action).copy()
        rewards = reward(obs, self._torque)
        self._torque = np.array(obs.torque)
        status = [self.batch.status(k) for k in range(self.num_envs)]
        failed = np.array([s is not None and s[0] in FAILED for s in status])
        ended = np.array([s is not None for s in status])
        error, terminated = self.task.ends(obs, failed)
        truncated = ended & ~terminated
        rewards -= np.where(terminated, self.task.penalty(obs.t), 0.0)
        for k in np.flatnonzero(self._autoreset):
            self.mu[k] = self.task.draw_mu(self.np_random)
            obs[k] = self.batch.reset_run(int(k), set={"ground.mu": float(self.mu[k])})
            self._torque[k] = 0.0
            rewards[k], terminated[k], truncated[k] = 0.0, False, False
        self._autoreset = terminated | truncated
        info = {"mu": self.mu.copy(), "position_error": error}
        return features(obs), rewards.astype(np.float64), terminated, truncated, info


def register_envs() -> None:
    """Registers ``twmr/SlipTracking-v0`` (and its vector form) with Gymnasium."""
    if "twmr/SlipTracking-v0" in gym.registry:
        return
    gym.register(
        id="twmr/SlipTracking-v0",
        entry_point="twmr.env:SlipTrackingEnv",
        vector_entry_point="twmr.env:SlipTrackingVectorEnv",
        max_episode_steps=None,
    )
