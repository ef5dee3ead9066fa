"""The one implementation of deniednav: a natively batched ``gymnasium.vector.VectorEnv``.

The env is data plus orchestration, gymnax's shape on numpy: a frozen :class:`~deniednav.envs.world.World` built
once from the config, a :class:`~deniednav.envs.state.BatchState` of per-environment arrays, and ``reset`` /
``step`` that sample episodes, advance the robots, judge the step and observe.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from deniednav.denial import shapes
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.envs.coverage import Coverage, cover
from deniednav.envs.docs import ENV_DOC
from deniednav.envs.frame import Frame, make_frame
from deniednav.envs.observations import Denied, observation_space
from deniednav.envs.state import INFO_KEYS, BatchConstants, BatchState
from deniednav.envs.task import GoalRule, Judged, Outcome, goal_vector, judge_step, sample_episodes
from deniednav.envs.time_limit import episode_kwargs, with_limit
from deniednav.envs.world import World
from deniednav.sensors.kinds import SENSORS, Sensor
from deniednav.sim.rng import seed_streams
from deniednav.sim.robot import advance_robots
from deniednav.sim.sampling import MAX_TRIES, SamplingError
from deniednav.validation import check_integer

__all__ = ["ACTION_HIGH", "ACTION_LOW", "INFO_KEYS", "DeniedNavVectorEnv"]

ACTION_LOW = np.array([0.0, -1.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0], dtype=np.float32)


class DeniedNavVectorEnv(VectorEnv):
    __doc__ = ENV_DOC

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5, "autoreset_mode": AutoresetMode.NEXT_STEP}
    _spec: EnvSpec | None = None

    def __init__(
        self,
        num_envs: int = 1,
        *,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        check_integer("num_envs", num_envs, 1, MAX_NUM_ENVS)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r} is not allowed; choose None or 'rgb_array'")
        self.config = EnvConfig.from_kwargs(**episode_kwargs(kwargs, max_episode_steps))
        self.world = World.build(self.config)
        """The map, robot, sensors and zones: built once, replaced only by :meth:`set_zone_scale`."""
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.single_observation_space = observation_space(self.config)
        self.single_action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.state = BatchState.zeros(self.num_envs, self.world.zone_center, len(self.config.zones))
        """Every environment's robot, episode, random streams and zone centres."""
        self.memory = self.world.sensors.memory(self.num_envs)
        """The sensors' recent clean readings, for the ``freeze`` and ``delay`` effects. Per environment too, but
        kept beside the state rather than in it: observing a subset addresses it by environment index
        (``Denied.envs``), and only the rows ``record`` marks are pushed, so it needs no subset / assign."""
        names = {sensor: zones.denied_names for sensor, zones in self.world.zones.items()}
        self.constants = BatchConstants.build(self.num_envs, names)
        self.seeded = False
        """Whether :meth:`reset` has seeded the batch (stepping before it is an error)."""

    def set_zone_scale(self, scale: float) -> None:
        """Shrink the square denial zones (``*_zone``; not ``config.zones``) to ``scale`` (0 to 1) of their side,
        for a curriculum that grows them during training. It takes effect at once; random zones drawn at a new
        episode start take the size of that moment."""
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0.0 <= scale <= 1.0:
            raise ValueError(f"scale must be a number in [0, 1], got {scale!r}")
        self.world = self.world.scaled(scale)

    def set_max_steps(self, max_steps: int) -> None:
        """Change the episode limit (``max_steps``, 1 to 1000000), and with it the step penalty ``-1 / max_steps``.
        Episodes under way end at the new limit."""
        self.config = dataclasses.replace(self.config, max_steps=max_steps)
        self.world = dataclasses.replace(self.world, config=self.config)

    @property
    def spec(self) -> EnvSpec | None:
        """gymnasium's spec of the environment (``gymnasium.make_vec`` sets it), its ``max_episode_steps`` the
        episode limit ``max_steps``."""
        return with_limit(self._spec, self.config.max_steps)

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._spec = value

    # ------------------------------------------------------------------ reset

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start new episodes. ``seed=s`` seeds environment ``i`` with ``s + i``; ``options["reset_mask"]``
        resets only the masked environments. The others are observed again without drawing from their sensor
        noise streams, so a masked reset does not change what they observe next."""
        mask = self._reset_mask(options)
        if seed is not None or not self.seeded:
            self._seed(seed, mask if self.seeded else np.ones(self.num_envs, dtype=np.bool_))
        s = self.state
        self._start_episodes(mask)
        s.needs_reset[mask] = False
        goal_vector(s.poses, s.goals, s.dist, s.angle)
        coverage = cover(self.world, s, self.constants)
        others = np.flatnonzero(~mask)
        kept = s.subset(others)  # observing the others again leaves their state as it was
        obs = self._observe(s, coverage, self.constants.index, record=mask, fresh=mask)
        s.assign(others, kept)
        return obs, self._info(coverage)

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray:
        if not options or options.get("reset_mask") is None:
            return np.ones(self.num_envs, dtype=np.bool_)
        mask = np.asarray(options["reset_mask"])
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), got {mask!r}")
        return mask

    def _seed(self, seed: int | list[int | None] | None, mask: np.ndarray) -> None:
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds: list[int | None] = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
        s = self.state
        for i in np.flatnonzero(mask):
            streams = seed_streams(seeds[i])
            s.episode_stream[i], s.sensor_stream[i] = streams["episode"], streams["sensor"]
        s.has_previous[mask] = False
        self.seeded = True

    def _start_episodes(self, mask: np.ndarray) -> None:
        """New episodes in the masked environments: spawn and goal, then every zone's centre, each drawn from the
        environment's episode stream in that order (square zones of the Lidar, camera, goal, then
        ``config.zones``)."""
        s, w = self.state, self.world
        if not self._sample_episodes(mask):
            raise SamplingError(self._sampling_failure())
        s.has_previous[mask] = True
        for sensor in SENSORS:
            square = w.zones[sensor].square
            if square is not None and square.placement == "random":
                shapes.draw_centers(square, mask, s.episode_stream, w.region.bounds, s.centers[sensor])
        for zone, starts in zip(self.config.zones, s.zone_starts, strict=True):
            shapes.draw_centers(zone, mask, s.episode_stream, w.region.bounds, starts)

    def _sample_episodes(self, mask: np.ndarray) -> bool:
        """Spawn, goal, and a fresh robot in every masked environment (False when the map has no room)."""
        c, r, s = self.config, self.world.region, self.state
        anchors = np.full((self.num_envs, 2), np.nan)  # NaN: the goal keeps its distance from the new spawn
        if c.goal_reference == "previous_pose":
            previous = mask & s.has_previous
            anchors[previous] = s.poses[previous, :2]
        goal = GoalRule(
            random=c.goal == "random",
            position=self.world.goal_position,
            min_distance=c.goal_min_distance,
            radius=c.goal_radius,
        )
        fields = (r.fields(), self.world.spawn, tuple(goal), anchors, s.robot_fields)
        return bool(sample_episodes(mask, s.episode_stream, *fields))

    def _sampling_failure(self) -> str:
        c = self.config
        if c.goal == "random":
            anchor = "spawn" if c.goal_reference == "spawn" else "previous episode's end (or the spawn)"
            need = (
                f"free spawn and goal points at least goal_min_distance={c.goal_min_distance:g} m apart (from the "
                f"{anchor})"
            )
        else:
            need = f"free spawn point at least goal_radius={c.goal_radius:g} m from the static goal"
        return (
            f"map {self.world.map.name!r}: no {need} found in {MAX_TRIES} random draws; the map's free space is too "
            "small for these settings: lower goal_min_distance or use a map with more free space"
        )

    # ------------------------------------------------------------------- step

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every environment by one control step. Actions outside the box are clipped to it."""
        if not self.seeded:
            raise RuntimeError("call reset() before step()")
        a = self._check_actions(actions)
        s, w, k = self.state, self.world, self.constants
        active, fresh = k.all, k.none
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and s.needs_reset.any():
            active, fresh = ~s.needs_reset, s.needs_reset.copy()
            self._start_episodes(s.needs_reset)
        collided = advance_robots(s.poses, s.wheels, a, self.config.dt, w.robot, w.body, active)
        reward = np.empty(self.num_envs)
        terminated = np.empty(self.num_envs, dtype=np.bool_)
        truncated = np.empty(self.num_envs, dtype=np.bool_)
        judged = Judged(dist=s.dist, angle=s.angle, reward=reward, terminated=terminated, truncated=truncated)
        judge_step(active, a, collided, s.robot_fields, self.world.rule_fields, tuple(judged))
        done = terminated | truncated
        coverage = cover(w, s, k)
        obs = self._observe(s, coverage, k.index, record=k.all, fresh=fresh)
        info = self._info(coverage, done)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            obs, info = self._autoreset_same_step(obs, info, done)
        elif self.autoreset_mode == AutoresetMode.NEXT_STEP:
            s.needs_reset[:] = done
        return obs, reward, terminated, truncated, info

    def _check_actions(self, actions: Any) -> np.ndarray:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2) = (num_envs, [v, w]), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(f"actions must be finite; NaN or inf in environment(s) {bad}: {a[bad].tolist()}")
        return a  # the kernels clip to the action box

    def _autoreset_same_step(self, obs: Any, info: dict[str, Any], done: np.ndarray) -> tuple[Any, dict[str, Any]]:
        rows = np.flatnonzero(done)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in rows:
            final_obs[i] = {k: v[i].copy() for k, v in obs.items()} if isinstance(obs, dict) else obs[i].copy()
        s = self.state
        self._start_episodes(done)
        goal_vector(s.poses, s.goals, s.dist, s.angle)
        coverage = cover(self.world, s, self.constants)
        part = s.subset(rows)  # observe the new episodes only: their rows, as a batch of their own
        fresh = self._observe(part, _rows(coverage, rows), rows, record=done[rows], fresh=done[rows])
        s.assign(rows, part)
        if isinstance(obs, dict):
            for key in obs:
                obs[key][rows] = fresh[key]
        else:
            obs[rows] = fresh
        new_info = self._info(coverage)
        new_info["final_obs"], new_info["_final_obs"] = final_obs, done
        new_info["final_info"], new_info["_final_info"] = info, done
        return obs, new_info

    # ------------------------------------------------------ observation, info

    def zone_flags(self) -> tuple[np.ndarray, np.ndarray]:
        """Whether each robot's reference point is inside a Lidar zone and inside a camera zone."""
        inside = cover(self.world, self.state, self.constants).inside
        return inside[Sensor.LIDAR], inside[Sensor.CAMERA]

    def goal_flags(self) -> np.ndarray:
        """Whether each robot's reference point is inside a goal (GNSS) zone."""
        return cover(self.world, self.state, self.constants).inside[Sensor.GOAL]

    def _observe(
        self, part: BatchState, coverage: Coverage, envs: np.ndarray, *, record: np.ndarray, fresh: np.ndarray
    ) -> Any:
        """Observations of the rows of ``part`` (environments ``envs``; the kernels advance its sensor streams in
        place); ``record`` marks the rows whose clean readings the memory keeps (a step, or the new episodes of a
        reset), ``fresh`` those starting an episode."""
        denied = Denied(envs=envs, **coverage.inside, severity=coverage.severity, record=record, fresh=fresh)
        p, memory = part, self.memory
        return self.world.sensors.observe(
            p.poses, p.goals, p.prev_actions, p.dist, p.angle, denied, p.sensor_stream, memory
        )

    def _info(self, coverage: Coverage, done: np.ndarray | None = None) -> dict[str, Any]:
        """A step's ``info``: every key of ``INFO_KEYS`` for every environment, and ``is_success`` for those whose
        episode ended this step (``done``; its ``_is_success`` mask marks them), as SB3 and gymnasium read it."""
        s = self.state
        info: dict[str, Any] = {
            "outcome": s.outcome.copy(),
            "position": s.poses[:, :2].copy(),
            "yaw": s.poses[:, 2].copy(),
            "goal": s.goals.copy(),
            "dist_to_goal": s.dist.copy(),
            "angle_to_goal": s.angle.copy(),
        }
        for sensor in SENSORS:
            info[f"in_{sensor}_zone"] = coverage.inside[sensor]
        info["steps"] = s.steps.copy()
        for sensor in SENSORS:
            inside = coverage.inside[sensor]
            if inside is self.constants.none:  # the sensor has no zone: nobody is denied (shared, read-only)
                info[f"{sensor}_denied_by"] = self.constants.undenied[sensor]
            else:
                info[f"{sensor}_denied_by"] = self.world.zones[sensor].denied_names[inside.view(np.uint8)]
        info.update(self.constants.info_masks)
        if done is not None and done.any():
            info["is_success"] = (s.outcome == Outcome.SUCCESS) & done
            info["_is_success"] = done.copy()
        return info

    # ----------------------------------------------------------------- render

    def frame(self, i: int = 0, *, camera: bool = True) -> Frame:
        """What environment ``i`` looks like now (map, robot, goal, zones, sensor readings), for a viewer; drawing
        it draws from no random stream. ``camera=False`` skips rendering its camera image."""
        coverage = cover(self.world, self.state, self.constants)
        return make_frame(self.world, self.state, coverage, i, camera)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """RGB views, one per environment (``render_mode="rgb_array"``): the map from above, beside the camera's
        image for the camera and fusion modalities."""
        if self.render_mode is None:
            return None
        from deniednav.envs.render import render_frame  # matplotlib loads only for a picture

        camera = self.config.modality != "lidar"
        return tuple(render_frame(self.frame(i, camera=camera)) for i in range(self.num_envs))


def _rows(coverage: Coverage, rows: np.ndarray) -> Coverage:
    """The coverage of the ``rows`` only."""
    inside = {sensor: values[rows] for sensor, values in coverage.inside.items()}
    return Coverage(inside, {sensor: values[rows] for sensor, values in coverage.severity.items()})
