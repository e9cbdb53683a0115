"""Gymnasium (>= 1.0) environments of the CoaxUAV, registered on import:

- ``CoaxSim/Hover-v0``: hold a point 5 m up from random initial offsets (±2 m, ±0.5 m/s,
  ±0.1 rad) in turbulence (0.5 m/s) with a random steady wind (up to 1 m/s);
- ``CoaxSim/Recover-v0``: hover at the point and recover from one of the thesis's disturbances,
  a force pulse (2–6 N for 0.1–0.5 s), a torque pulse (0.02–0.08 N·m for 0.1–0.5 s) or a gust
  (2–6 m/s for 1 s), applied 0.5–2 s into the episode; rewarded by the thesis's figures of merit:
  the distance from the point at every step, and a bonus for being settled (within 0.1 m and
  0.1 m/s) at the end.

Both step the 6-DOF vehicle with realistic actuators at 1 ms; one environment step is
``control_dt`` = 0.02 s (20 physics steps, 50 Hz). Episodes last 10 s (500 steps).

Observation (float32, 12): position error (vehicle − target, NED, m), velocity (NED, m/s),
roll, pitch, yaw (rad), body rates (FRD, rad/s).

Action (float32, 4, each in [−1, 1]), by ``action_type``:

- ``"direct"``: thrust (−1 → 0 N, 1 → the thrust limit, 18 N), gimbal roll and pitch (± the
  gimbal limit, 14°), yaw torque (± the yaw torque limit);
- ``"attitude"``: thrust as above, roll and pitch targets (± 0.35 rad) and a yaw target (± π
  rad), flown by the thesis's inner loop (``Feedback.attitude``).

``HoverVectorEnv`` / ``RecoverVectorEnv`` are native vector environments over one
:class:`coaxsim.Fleet`: all sub-environments step in one call, with next-step autoreset.
``gymnasium.make_vec("CoaxSim/Hover-v0", num_envs=1024, vectorization_mode="vector_entry_point")``
builds one. :func:`thesis_policy` turns the thesis's state feedback into actions.
"""

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import Feedback, Fleet, Vehicle, state_slice

CONTROL_DT = 0.02
EPISODE_STEPS = 500
TARGET = np.array([0.0, 0.0, -5.0])
MAX_TILT = 0.35

_POS, _VEL, _EUL, _RATES = (state_slice(n) for n in ("position_ned", "velocity_ned", "euler", "body_rates"))
_GROUND = state_slice("on_ground")


def _limits(vehicle_or_fleet_params):
    p = vehicle_or_fleet_params
    return (p("limits.thrust_max"), math.radians(p("limits.gimbal_max_deg")), p("controller.yaw_torque_max"))


def _scale(actions, limits, action_type):
    """(n, 4) actions in [−1, 1] to physical values: thrust N, then the gimbal (rad) and yaw
    torque (N·m) for "direct", or roll, pitch and yaw targets (rad) for "attitude"."""
    a = np.clip(actions, -1.0, 1.0)
    f_max, g_max, tq_max = limits
    u = np.empty(a.shape)
    u[:, 0] = (a[:, 0] + 1.0) * 0.5 * f_max
    if action_type == "direct":
        u[:, 1:3] = a[:, 1:3] * g_max
        u[:, 3] = a[:, 3] * tq_max
    else:
        u[:, 1:3] = a[:, 1:3] * MAX_TILT
        u[:, 3] = a[:, 3] * math.pi
    return np.ascontiguousarray(u)


def _observation(states):
    """(n, 12) float32 observations from (n, 25) state rows."""
    obs = np.empty((states.shape[0], 12), dtype=np.float32)
    obs[:, 0:3] = states[:, _POS] - TARGET
    obs[:, 3:6] = states[:, _VEL]
    obs[:, 6:9] = states[:, _EUL]
    obs[:, 9:12] = states[:, _RATES]
    return np.clip(obs, -OBS_HIGH, OBS_HIGH)


def _reward(obs, kind, last, crashed, settled_bonus=5.0):
    """Per step: ``control_dt·(1/(1 + distance) − 0.05·speed − 0.005·|rates|)``, −5 for a crash;
    Recover adds ``settled_bonus`` when the episode ends settled (within 0.1 m and 0.1 m/s)."""
    dist = np.linalg.norm(obs[:, 0:3], axis=1)
    speed = np.linalg.norm(obs[:, 3:6], axis=1)
    rates = np.linalg.norm(obs[:, 9:12], axis=1)
    r = (1.0 / (1.0 + dist) - 0.05 * speed - 0.005 * rates) * CONTROL_DT
    r = r - np.where(crashed, 5.0, 0.0)
    if kind == "recover":
        settled = (dist < 0.1) & (speed < 0.1)
        r = r + np.where(last & settled, settled_bonus, 0.0)
    return r


def _crashed(states, obs):
    tilt = np.maximum(np.abs(obs[:, 6]), np.abs(obs[:, 7]))
    return (states[:, _GROUND][:, 0] > 0.5) | (np.linalg.norm(obs[:, 0:3], axis=1) > 20.0) | (tilt > 1.2)


class _Episode:
    """What a task draws at reset: initial offsets and its disturbance schedule."""

    def __init__(self, kind, rng):
        self.kind = kind
        if kind == "hover":
            self.pos = TARGET + rng.uniform(-2.0, 2.0, 3)
            self.vel = rng.uniform(-0.5, 0.5, 3)
            self.euler = rng.uniform(-0.1, 0.1, 3)
            w = rng.uniform(-1.0, 1.0, 3)
            w[2] = 0.0
            self.wind = w
            self.pulse = None
        else:
            self.pos, self.vel, self.euler, self.wind = TARGET.copy(), np.zeros(3), np.zeros(3), np.zeros(3)
            which = int(rng.integers(3))
            start = rng.uniform(0.5, 2.0)
            direction = rng.normal(size=3)
            direction[2] *= 0.3
            direction /= np.linalg.norm(direction)
            if which == 0:
                self.pulse = ("force", start, rng.uniform(0.1, 0.5), direction * rng.uniform(2.0, 6.0))
            elif which == 1:
                self.pulse = ("torque", start, rng.uniform(0.1, 0.5), direction * rng.uniform(0.02, 0.08))
            else:
                d = direction.copy()
                d[2] = 0.0
                self.pulse = ("wind", start, 1.0, d / max(np.linalg.norm(d), 1e-9) * rng.uniform(2.0, 6.0))
        self.seed = int(rng.integers(2**62))

    def disturbance(self, t):
        """(force NED, torque body, wind NED) at time t."""
        force, torque, wind = np.zeros(3), np.zeros(3), self.wind.copy()
        if self.pulse is not None:
            what, start, length, v = self.pulse
            if start <= t < start + length:
                if what == "force":
                    force = v
                elif what == "torque":
                    torque = v
                else:
                    wind = wind + v
        return force, torque, wind


#: Observation bounds: position error and velocity (m, m/s), angles (rad), rates (rad/s);
#: observations are clipped to them (an episode ends 20 m from the target).
OBS_HIGH = np.array([25.0] * 3 + [30.0] * 3 + [math.pi] * 3 + [50.0] * 3, dtype=np.float32)


def _spaces():
    obs = spaces.Box(-OBS_HIGH, OBS_HIGH, dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    return obs, act


class _Task(gym.Env):
    metadata = {"render_modes": []}
    kind = "hover"

    def __init__(self, action_type="direct", turbulence=0.5):
        if action_type not in ("direct", "attitude"):
            raise ValueError(f'action_type {action_type!r}: expected "direct" or "attitude"')
        self.action_type = action_type
        self.turbulence = turbulence if self.kind == "hover" else 0.0
        self.observation_space, self.action_space = _spaces()
        self.vehicle = Vehicle()
        self.feedback = Feedback("computed")
        self.limits = _limits(self.vehicle.param)
        self.episode = None
        self.steps = 0

    def _command(self, action):
        u = _scale(np.asarray(action, dtype=np.float64)[None, :], self.limits, self.action_type)[0]
        if self.action_type == "direct":
            return u
        return self.feedback.attitude(self.vehicle, *u)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.episode = _Episode(self.kind, self.np_random)
        e = self.episode
        self.vehicle.reset(position=list(e.pos), velocity=list(e.vel), euler=list(e.euler), seed=e.seed)
        self.vehicle.set_disturbance(turbulence=self.turbulence)
        self.steps = 0
        return self._obs(), {}

    def _obs(self):
        return _observation(self.vehicle.state_vector()[None, :])[0]

    def step(self, action):
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action {action!r}: must be finite")
        u = self._command(action)
        force, torque, wind = self.episode.disturbance(self.steps * CONTROL_DT)
        self.vehicle.set_disturbance(force_ned=list(force), torque_body=list(torque), wind_ned=list(wind))
        self.vehicle.step(u, steps=int(round(CONTROL_DT / self.vehicle.dt)))
        self.steps += 1
        states = self.vehicle.state_vector()[None, :]
        obs = _observation(states)
        truncated = self.steps >= EPISODE_STEPS
        terminated = bool(_crashed(states, obs)[0])
        reward = float(_reward(obs, self.kind, np.array([truncated]), np.array([terminated]))[0])
        return obs[0], reward, terminated, truncated, {}


class HoverEnv(_Task):
    """``CoaxSim/Hover-v0``: see the module's docstring."""
    kind = "hover"


class RecoverEnv(_Task):
    """``CoaxSim/Recover-v0``: see the module's docstring."""
    kind = "recover"


def thesis_policy(env):
    """The thesis's state feedback toward the target as an action of ``env`` (a single
    environment with ``action_type="direct"``, or a vector environment): a function of the
    observation that reads the vehicle's state itself."""
    base = env.unwrapped if hasattr(env, "unwrapped") else env
    f_max, g_max, tq_max = base.limits

    def to_action(u):
        u = np.atleast_2d(u)
        a = np.stack([u[:, 0] / f_max * 2.0 - 1.0, u[:, 1] / g_max, u[:, 2] / g_max, u[:, 3] / tq_max], axis=1)
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    if isinstance(base, _VectorTask):
        targets = np.tile(TARGET, (base.num_envs, 1))
        return lambda obs: to_action(base.feedback.fleet(base.fleet, targets))
    return lambda obs: to_action(base.feedback(base.vehicle, list(TARGET)))[0]


_AUTORESET = getattr(getattr(gym.vector, "AutoresetMode", None), "NEXT_STEP", None)


class _VectorTask(gym.vector.VectorEnv):
    kind = "hover"

    def __init__(self, num_envs=1024, action_type="direct", turbulence=0.5, threads=None,
                 max_episode_steps=EPISODE_STEPS):
        if action_type not in ("direct", "attitude"):
            raise ValueError(f'action_type {action_type!r}: expected "direct" or "attitude"')
        self.num_envs = int(num_envs)
        self.episode_steps = int(max_episode_steps)
        self.action_type = action_type
        self.turbulence = turbulence if self.kind == "hover" else 0.0
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": _AUTORESET} if _AUTORESET is not None else {}
        self.fleet = Fleet(self.num_envs, threads=threads)
        self.feedback = Feedback("computed")
        probe = Vehicle()
        self.limits = _limits(probe.param)
        self.physics_steps = int(round(CONTROL_DT / self.fleet.dt))
        self.steps = np.zeros(self.num_envs, dtype=np.int64)
        self.done = np.zeros(self.num_envs, dtype=bool)
        self.episodes = [None] * self.num_envs
        self._rng = np.random.default_rng()
        self._episode_count = 0

    def _start(self, mask):
        n = self.num_envs
        pos, vel, eul = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        idx = np.flatnonzero(mask)
        for i in idx:
            e = _Episode(self.kind, self._rng)
            self.episodes[i] = e
            pos[i], vel[i], eul[i] = e.pos, e.vel, e.euler
        self._episode_count += 1
        self.fleet.reset(mask=mask, positions=pos, velocities=vel, euler=eul, reseed=self._episode_count * n)
        self.steps[mask] = 0
        if self.kind == "hover":
            self.fleet.set_disturbance(wind_ned=np.ascontiguousarray([e.wind for e in self.episodes]))

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._episode_count = 0
        self.fleet.set_disturbance(turbulence=self.turbulence)
        self._start(np.ones(self.num_envs, dtype=bool))
        self.done[:] = False
        return _observation(self.fleet.states()), {}

    def _commands(self, actions):
        u = _scale(actions, self.limits, self.action_type)
        if self.action_type == "direct":
            return u
        return self.feedback.fleet_attitude(self.fleet, u)

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 4) or not np.all(np.isfinite(actions)):
            raise ValueError(f"actions: expected a finite ({self.num_envs}, 4) array")
        restart = self.done.copy()
        if restart.any():
            self._start(restart)
        self._disturb()
        self.fleet.step(self._commands(actions), steps=self.physics_steps)
        self.steps += 1
        states = self.fleet.states()
        obs = _observation(states)
        truncated = self.steps >= self.episode_steps
        terminated = _crashed(states, obs)
        reward = _reward(obs, self.kind, truncated, terminated)
        # Sub-environments reset this step report their first observation and nothing else.
        reward[restart] = 0.0
        terminated[restart] = False
        truncated[restart] = False
        self.done = terminated | truncated
        return obs, reward, terminated, truncated, {}

    def _disturb(self):
        if self.kind == "hover":
            return
        force, torque, wind = np.zeros((self.num_envs, 3)), np.zeros((self.num_envs, 3)), np.zeros((self.num_envs, 3))
        for i, e in enumerate(self.episodes):
            force[i], torque[i], wind[i] = e.disturbance(self.steps[i] * CONTROL_DT)
        self.fleet.set_disturbance(force_ned=force, torque_body=torque, wind_ned=wind)


class HoverVectorEnv(_VectorTask):
    """``CoaxSim/Hover-v0`` as a native vector environment over one Fleet."""
    kind = "hover"


class RecoverVectorEnv(_VectorTask):
    """``CoaxSim/Recover-v0`` as a native vector environment over one Fleet."""
    kind = "recover"


for _name, _env, _vec in (("CoaxSim/Hover-v0", "HoverEnv", "HoverVectorEnv"), ("CoaxSim/Recover-v0", "RecoverEnv", "RecoverVectorEnv")):
    if _name not in gym.registry:
        gym.register(_name, entry_point=f"coaxsim.gym:{_env}", vector_entry_point=f"coaxsim.gym:{_vec}",
                     max_episode_steps=EPISODE_STEPS)
