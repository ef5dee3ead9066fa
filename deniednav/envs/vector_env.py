"""The one implementation of deniednav: a natively batched ``gymnasium.vector.VectorEnv``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from deniednav.denial import shapes, zones
from deniednav.denial.registry import is_graded
from deniednav.denial.zones import ZoneSpec
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.envs.docs import ENV_DOC
from deniednav.envs.observations import Denied, Sensors, observation_space
from deniednav.envs.task import goal_vector, judge_step, sample_episodes
from deniednav.sensors.kinds import SENSOR_NAMES as SENSORS
from deniednav.sim.geometry import compile_map, distance_to_geometry, free_points
from deniednav.sim.maps import load_map
from deniednav.sim.rng import seed_streams
from deniednav.sim.robot import RobotParams, advance_robots
from deniednav.sim.sampling import MAX_TRIES, SamplingError, SamplingRegion
from deniednav.validation import check_integer

ACTION_LOW = np.array([0.0, -1.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0], dtype=np.float32)

INFO_KEYS = ("outcome", "position", "yaw", "goal", "dist_to_goal", "angle_to_goal", "in_lidar_zone",
             "in_camera_zone", "in_goal_zone", "steps", "lidar_denied_by", "camera_denied_by",
             "goal_denied_by")  # fmt: skip
SAMPLING_GRID = 0.05
"""Spacing of the grid on which a map's free points are checked to lie outside every obstacle [m]."""


class DeniedNavVectorEnv(VectorEnv):
    __doc__ = ENV_DOC

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        check_integer("num_envs", num_envs, 1, MAX_NUM_ENVS)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r} is not allowed; choose None or 'rgb_array'")
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.map = load_map(self.config.map)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.robot = RobotParams(wheel_ramp=self.config.wheel_ramp)
        geometry = compile_map(self.map)
        self.body = geometry.at_height(self.robot.body_height)
        self.sensors = Sensors.build(self.config, geometry)
        self.region = SamplingRegion.from_map(self.map)
        self.lidar_zone, self.camera_zone, self.goal_zone = self._square_zones(1.0)
        self._check_places()
        self.single_observation_space = observation_space(self.config)
        self.single_action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._allocate_state(self.num_envs)
        self._allocate_denial(self.num_envs)

    def _check_places(self) -> None:
        """Every zone fits the map, and every configured point lies on it."""
        for sensor in SENSORS:
            getattr(self, f"{sensor}_zone").validate(self.region.bounds, sensor)
        for zone in self.config.zones:
            zone.validate(self.region.bounds)
        self._check_inside_map("goal_position", self.config.goal_position)
        self._check_inside_map("zone_center", self.config.zone_center)
        if self.config.spawn_pose is not None:
            self._check_inside_map("spawn_pose", self.config.spawn_pose[:2])
        self._check_free_places()

    def _check_free_places(self) -> None:
        """A static goal lies outside every obstacle; a static spawn leaves the robot's body clear of every
        obstacle it can meet, and away from a static goal (else every episode would start ended)."""
        c, body = self.config, self.body
        gx, gy = c.goal_position
        if c.goal == "static" and distance_to_geometry(body, np.array(gx), np.array(gy)) <= 0.0:
            raise ValueError(f"goal_position={(gx, gy)} lies inside an obstacle of map {self.map.name!r}: the goal "
                             "could never be reached; pick a free point")  # fmt: skip
        if c.spawn_pose is None or c.goal != "static":
            self._check_sampled_places()
        if c.spawn_pose is None:
            return
        x, y, yaw = c.spawn_pose
        bx, by = x - self.robot.body_offset * np.cos(yaw), y - self.robot.body_offset * np.sin(yaw)
        clear = float(distance_to_geometry(body, np.array(bx), np.array(by)))
        if clear < self.robot.body_radius:
            raise ValueError(f"spawn_pose={(x, y, yaw)} puts the robot's body (a disk of radius "
                             f"{self.robot.body_radius:g} m) {'inside' if clear <= 0 else 'against'} an obstacle of "
                             f"map {self.map.name!r} ({clear:.3f} m from it): every episode would start in a "
                             "collision; pick a free point")  # fmt: skip
        if c.goal == "static" and np.hypot(x - gx, y - gy) < c.goal_radius:
            raise ValueError(f"spawn_pose={(x, y, yaw)} lies within goal_radius={c.goal_radius:g} m of "
                             f"goal_position={(gx, gy)}: every episode would start at the goal; move one of "
                             "them")  # fmt: skip

    def _check_sampled_places(self) -> None:
        """The points the map lets spawns and goals be drawn from (its keep-out list or clearance) lie outside every
        obstacle: checked on a 5 cm grid of the spawn bounds, so a map whose keep-out list misses an obstacle is an
        error here, not robots spawned inside it."""
        b = self.map.spawn_bounds
        xs, ys = np.meshgrid(np.arange(b.x0, b.x1, SAMPLING_GRID), np.arange(b.y0, b.y1, SAMPLING_GRID))
        free = free_points(self.map, xs, ys)
        inside = free & (distance_to_geometry(self.body, xs, ys) <= 0.0)
        if inside.any():
            x, y = float(xs[inside][0]), float(ys[inside][0])
            raise ValueError(f"map {self.map.name!r} lets spawns and goals be drawn inside an obstacle (at "
                             f"({x:.2f}, {y:.2f}), {int(inside.sum())} points of a {SAMPLING_GRID * 100:g} cm grid): "
                             "cover its obstacles with keepout rectangles, or drop keepout and give a clearance "
                             "> 0")  # fmt: skip

    def _allocate_state(self, n: int) -> None:
        """The robots' and episodes' state, and the constant masks a step hands out."""
        self.poses = np.zeros((n, 3))
        self.wheels = np.zeros((n, 2))
        self.prev_actions = np.zeros((n, 2))
        self.goals = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.episode_stream = np.zeros(n, dtype=np.uint64)
        self.sensor_stream = np.zeros(n, dtype=np.uint64)
        self._seeded = False
        self._has_previous = np.zeros(n, dtype=np.bool_)
        """Whether an environment ran an episode since it was seeded (its final pose anchors a ``previous_pose``
        goal)."""
        self._anchors = np.full((n, 2), np.nan)
        self._needs_reset = np.zeros(n, dtype=np.bool_)
        self._dist = np.zeros(n)
        self._angle = np.zeros(n)
        self._outcome = np.zeros(n, dtype=np.int8)
        self._index = np.arange(n)
        self._ones = np.ones(n)
        self._all = np.ones(n, dtype=np.bool_)
        self._all.flags.writeable = False
        self._info_masks = {"_" + key: self._all for key in INFO_KEYS}
        self._none = np.zeros(n, dtype=np.bool_)
        self._none.flags.writeable = False
        spawn = self.config.spawn_pose
        self._spawn = np.full(3, np.nan) if spawn is None else np.asarray(spawn, dtype=np.float64)
        self._goal_position = np.asarray(self.config.goal_position, dtype=np.float64)

    def _allocate_denial(self, n: int) -> None:
        """Where the zones are, what the effects remember, and what the step reports of them."""
        self.lidar_centers = np.tile(np.asarray(self.config.zone_center, dtype=np.float64), (n, 1))
        self.camera_centers = self.lidar_centers.copy()
        self.goal_centers = self.lidar_centers.copy()
        self.zone_starts = np.zeros((len(self.config.zones), n, 2))
        """Where each of ``config.zones`` is at each environment's episode start [m]."""
        self.memory = self.sensors.memory(n)
        """The sensors' recent clean readings, for the ``freeze`` and ``delay`` effects."""
        self._further = {sensor: any(z.sensor == sensor for z in self.config.zones) for sensor in SENSORS}
        self._falloff = {sensor: self._falls_off(sensor) for sensor in SENSORS}
        """Per sensor, whether its square zone falls off, for the sensors whose severity is needed: a graded
        effect, in a zone that falls off (others get ones)."""
        self._denied_names = {sensor: np.array(["", self.config.effect(sensor)[0]]) for sensor in SENSORS}
        self._undenied = {sensor: np.full(n, "", names.dtype) for sensor, names in self._denied_names.items()}
        for undenied in self._undenied.values():
            undenied.flags.writeable = False

    def _falls_off(self, sensor: str) -> bool | None:
        """Whether the sensor's square zone falls off; None when its severity is 1 wherever it is denied."""
        name = self.config.effect(sensor)[0]
        if not is_graded(sensor, name):
            return None
        square = self.config.zone_falloff or (sensor == "camera" and name == "gaussian")
        further = any(z.sensor == sensor and z.falloff for z in self.config.zones)
        return square if square or further else None

    def _check_inside_map(self, name: str, point: tuple[float, ...]) -> None:
        x0, x1, y0, y1 = self.region.bounds
        if not (x0 <= point[0] <= x1 and y0 <= point[1] <= y1):
            raise ValueError(
                f"{name}={tuple(point)} lies outside map {self.map.name!r}: x must be in [{x0:g}, {x1:g}] and "
                f"y in [{y0:g}, {y1:g}] m"
            )

    def set_zone_scale(self, scale: float) -> None:
        """Shrink the square denial zones (``*_zone``; not ``config.zones``) to ``scale`` (0 to 1) of their side,
        for a curriculum that grows them during training. It takes effect at once; random zones drawn at a new
        episode start take the size of that moment."""
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0.0 <= scale <= 1.0:
            raise ValueError(f"scale must be a number in [0, 1], got {scale!r}")
        self.lidar_zone, self.camera_zone, self.goal_zone = self._square_zones(scale)

    def _square_zones(self, scale: float) -> tuple[ZoneSpec, ZoneSpec, ZoneSpec]:
        """The Lidar, camera and goal square zones at ``scale`` of their configured sides."""
        c = self.config

        def square(side: float) -> ZoneSpec:
            return ZoneSpec(side * scale, c.zone_placement, c.zone_center)

        return square(c.lidar_zone), square(c.camera_zone), square(c.goal_zone)

    # ------------------------------------------------------------------ reset

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start new episodes. ``seed=s`` seeds environment ``i`` with ``s + i``; ``options["reset_mask"]``
        resets only the masked environments. The others are observed again without drawing from their sensor
        noise streams, so a masked reset does not change what they observe next."""
        mask = self._reset_mask(options)
        if seed is not None or not self._seeded:
            self._seed(seed, mask if self._seeded else np.ones(self.num_envs, dtype=np.bool_))
        self._start_episodes(mask)
        self._needs_reset[mask] = False
        goal_vector(self.poses, self.goals, self._dist, self._angle)
        flags, severity = self._flags()
        kept = self.sensor_stream[~mask]
        obs = self._observe(flags, severity, record=mask, fresh=mask)
        self.sensor_stream[~mask] = kept
        return obs, self._info(flags)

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
        for i in np.flatnonzero(mask):
            state = seed_streams(seeds[i])
            self.episode_stream[i], self.sensor_stream[i] = state["episode"], state["sensor"]
        self._has_previous[mask] = False
        self._seeded = True

    def _start_episodes(self, mask: np.ndarray) -> None:
        c, r = self.config, self.region
        self._anchors[:] = np.nan  # NaN: the goal keeps its distance from the new spawn
        if c.goal_reference == "previous_pose":
            previous = mask & self._has_previous
            self._anchors[previous] = self.poses[previous, :2]
        ok = sample_episodes(
            mask, self.episode_stream, r.bounds, r.keep_in, r.keepout, r.clearance, r.boxes, r.circles,
            self._spawn, c.goal == "random", self._goal_position, c.goal_min_distance, c.goal_radius, self._anchors,
            self.poses, self.goals, self.wheels, self.prev_actions, self.steps, self._outcome,
        )  # fmt: skip
        self._has_previous[mask] = True
        if not ok:
            anchor = "spawn" if c.goal_reference == "spawn" else "previous episode's end (or the spawn)"
            need = (
                f"free spawn and goal points at least goal_min_distance={c.goal_min_distance:g} m apart (from the "
                f"{anchor})"
                if c.goal == "random"
                else f"free spawn point at least goal_radius={c.goal_radius:g} m from the static goal"
            )
            raise SamplingError(f"map {self.map.name!r}: no {need} found in {MAX_TRIES} random draws; the map's free "
                                "space is too small for these settings: lower goal_min_distance or use a map with "
                                "more free space")  # fmt: skip
        placed = ((self.lidar_zone, self.lidar_centers), (self.camera_zone, self.camera_centers),
                  (self.goal_zone, self.goal_centers))  # fmt: skip
        for spec, centers in placed:
            if spec.active and spec.placement == "random":
                zones.sample_centers(mask, self.episode_stream, spec.side, r.bounds, centers)
        for zone, starts in zip(self.config.zones, self.zone_starts, strict=True):
            shapes.draw_centers(zone, mask, self.episode_stream, r.bounds, starts)

    # ------------------------------------------------------------------- step

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every environment by one control step. Actions outside the box are clipped to it."""
        if not self._seeded:
            raise RuntimeError("call reset() before step()")
        a = self._check_actions(actions)
        fresh = self._none
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._needs_reset.any():
            active, fresh = ~self._needs_reset, self._needs_reset.copy()
            self._start_episodes(self._needs_reset)
        else:
            active = self._all
        collided = advance_robots(self.poses, self.wheels, a, self.config.dt, self.robot, self.body, active)
        reward = np.empty(self.num_envs)
        terminated = np.empty(self.num_envs, dtype=np.bool_)
        truncated = np.empty(self.num_envs, dtype=np.bool_)
        judge_step(
            active, a, self.prev_actions, self.poses, self.goals, collided, self.steps, self.config.goal_radius,
            self.config.max_steps, self.config.step_penalty, self._dist, self._angle, self._outcome, reward,
            terminated, truncated,
        )  # fmt: skip
        done = terminated | truncated
        flags, severity = self._flags()
        obs = self._observe(flags, severity, record=self._all, fresh=fresh)
        info = self._info(flags)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            obs, info = self._autoreset_same_step(obs, info, done)
        elif self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._needs_reset = done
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
        self._start_episodes(done)
        goal_vector(self.poses, self.goals, self._dist, self._angle)
        flags, severity = self._flags()
        fresh = self._observe(flags, severity, done, record=done, fresh=done)
        if isinstance(obs, dict):
            for key in obs:
                obs[key][rows] = fresh[key]
        else:
            obs[rows] = fresh
        new_info = self._info(flags)
        new_info["final_obs"], new_info["_final_obs"] = final_obs, done
        new_info["final_info"], new_info["_final_info"] = info, done
        return obs, new_info

    # ------------------------------------------------------ observation, info

    def zone_flags(self) -> tuple[np.ndarray, np.ndarray]:
        """Whether each robot's reference point is inside a Lidar zone and inside a camera zone."""
        return self._zone_state("lidar")[0], self._zone_state("camera")[0]

    def goal_flags(self) -> np.ndarray:
        """Whether each robot's reference point is inside a goal (GNSS) zone."""
        return self._zone_state("goal")[0]

    def _flags(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], dict[str, np.ndarray]]:
        """Inside a Lidar, a camera and a goal zone, and each sensor's severity (see :attr:`Denied.severity`),
        once per step."""
        lidar, camera, goal = (self._zone_state(sensor) for sensor in SENSORS)
        return (lidar[0], camera[0], goal[0]), {"lidar": lidar[1], "camera": camera[1], "goal": goal[1]}

    def _zone_state(self, sensor: str) -> tuple[np.ndarray, np.ndarray]:
        """Inside the sensor's square zone or any of its further zones, and how strongly its graded effect acts
        there (the deepest zone sets it; ones where the effect is not graded or no zone falls off)."""
        spec, centers = getattr(self, f"{sensor}_zone"), getattr(self, f"{sensor}_centers")
        inside = zones.inside(self.poses[:, :2], centers, spec.side) if spec.active else self._none
        falloff = self._falloff[sensor]
        severity = self._ones
        if falloff is not None:  # a graded effect in a zone that falls off
            severity = (zones.severity(self.poses[:, :2], centers, spec.side) if falloff and spec.active
                        else inside.astype(np.float64))  # fmt: skip
        if not self._further[sensor]:
            return inside, severity
        for zone, starts in zip(self.config.zones, self.zone_starts, strict=True):
            if zone.sensor == sensor:
                _, covered, depth = shapes.zone_state(zone, starts, self.steps * self.config.dt, self.poses[:, :2],
                                                      self.region.bounds)  # fmt: skip
                inside = inside | covered
                severity = severity if falloff is None else np.maximum(severity, depth)
        return inside, severity

    def _observe(
        self, flags: tuple[np.ndarray, np.ndarray, np.ndarray], severity: dict[str, np.ndarray],
        rows: np.ndarray | None = None, *, record: np.ndarray, fresh: np.ndarray,
    ) -> Any:  # fmt: skip
        """Observations of all environments, or of the ``rows`` (a mask) only; ``record`` marks the environments
        whose clean readings the memory keeps (a step, or the new episodes of a reset), ``fresh`` those starting
        an episode."""
        in_lidar, in_camera, in_goal = flags
        if rows is None:  # the whole batch: the kernels advance the streams in place
            denied = Denied(self._index, in_lidar, in_camera, in_goal, severity, record, fresh)
            return self.sensors.observe(self.poses, self.goals, self.prev_actions, self._dist, self._angle, denied,
                                        self.sensor_stream, self.memory)  # fmt: skip
        index = np.flatnonzero(rows)
        severity = {sensor: values[index] for sensor, values in severity.items()}
        denied = Denied(index, in_lidar[index], in_camera[index], in_goal[index], severity, record[index],
                        fresh[index])  # fmt: skip
        stream = self.sensor_stream[index]
        obs = self.sensors.observe(self.poses[index], self.goals[index], self.prev_actions[index], self._dist[index],
                                   self._angle[index], denied, stream, self.memory)  # fmt: skip
        self.sensor_stream[index] = stream  # the kernels advanced the copy
        return obs

    def _info(self, flags: tuple[np.ndarray, np.ndarray, np.ndarray]) -> dict[str, Any]:
        info: dict[str, Any] = {
            "outcome": self._outcome.copy(),
            "position": self.poses[:, :2].copy(),
            "yaw": self.poses[:, 2].copy(),
            "goal": self.goals.copy(),
            "dist_to_goal": self._dist.copy(),
            "angle_to_goal": self._angle.copy(),
            "in_lidar_zone": flags[0],
            "in_camera_zone": flags[1],
            "in_goal_zone": flags[2],
            "steps": self.steps.copy(),
        }
        for sensor, inside in zip(SENSORS, flags, strict=True):
            if inside is self._none:  # the sensor has no zone: nobody is denied (a shared, read-only answer)
                info[f"{sensor}_denied_by"] = self._undenied[sensor]
            else:
                info[f"{sensor}_denied_by"] = self._denied_names[sensor][inside.view(np.uint8)]
        info.update(self._info_masks)
        return info

    # ----------------------------------------------------------------- render

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Top-down RGB views, one per environment (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        from deniednav.viz.topdown import render_topdown

        return tuple(render_topdown(self, i) for i in range(self.num_envs))
