"""The environment docstring, in gymnasium's template, shared by the vector env and its one-env view."""

ENV_DOC = """
## Description

A Pioneer 3-DX robot must drive to a goal in a 10 m maze (the Gazebo world of Wisniewski et al., "Benchmarking
Deep Reinforcement Learning for Navigation in Denied Sensor Environments") with a 180 degree Lidar, a forward
camera, or both, while square denial zones add heavy noise to the Lidar or black out the camera. The world,
robot and sensors are simulated in batched numba kernels in simulated time only (no ROS, no Gazebo, no wall
clock). ``DeniedNavVectorEnv`` is the one implementation; ``DeniedNavEnv`` is its ``num_envs=1`` view.

Registered ids: ``deniednav/Lidar-v0`` (random goal), ``deniednav/Camera-v0`` (static goal at the origin),
``deniednav/Fusion-v0`` (random goal). Each has a vector entry point:
``gymnasium.make_vec(id, num_envs=64, vectorization_mode="vector_entry_point")``.

## Action Space

``Box([0, -1], [1, 1], (2,), float32)``: linear speed ``v`` [m/s] (no reverse) and angular speed ``w``
[rad/s], positive ``w`` turning left. An action outside the box is clipped to it; an action with NaN or inf
raises ``ValueError``. Each wheel's speed changes by at most 1.8 m/s^2 (``wheel_ramp``).

## Observation Space

``lidar``: ``Box(float32, (24,))``:

| Num | Observation                                   | Min | Max |
|-----|-----------------------------------------------|-----|-----|
| 0   | distance to goal / 10, capped at 1            | 0   | 1   |
| 1   | (angle to goal + pi) / (2 pi), wrapped        | 0   | 1   |
| 2   | previous ``v``                                | 0   | 1   |
| 3   | previous ``w``                                | -1  | 1   |
| 4-23| Lidar sector minimum / 10, rightmost first    | 0   | 1   |

``camera``: ``Box(uint8, (H, W, 3))``, RGB (the reference delivered BGR), 160 x 160 by default.
``fusion``: ``Dict(image=<camera>, vector=<lidar>)``.

## Rewards

+1 when the goal is reached, -1 on a collision, otherwise ``-1 / max_steps`` (-0.02) per step.

## Starting State

Spawn uniform over the map's free space (outside every keep-out region), yaw uniform in [-pi, pi). Random
goal: a free point at least ``goal_min_distance`` (4 m) from where the environment's previous episode ended
(``goal_reference="previous_pose"``, the reference's rule; an environment's first episode after seeding, and so
every episode of a seeded evaluation, measures from its spawn) or from the new spawn (``"spawn"``); static goal:
``goal_position``.
Random zones: centre uniform in [-5 + s/2, 5 - s/2]^2, independent of robot and goal, every episode.

## Episode End

Terminated with ``info["outcome"] == Outcome.SUCCESS`` when the reference point is within ``goal_radius``
(0.5 m) of the goal (checked first), with ``Outcome.COLLISION`` when the body disk (radius 0.25 m, 0.045 m
behind the reference point) touches an obstacle anywhere along the step's motion. Truncated with
``Outcome.TIMEOUT`` after ``max_steps`` (50) steps: gymnasium's ``max_episode_steps`` (``gymnasium.make(id,
max_episode_steps=N)``, ``make_vec``, or a ``TimeLimit`` around the env) sets that limit, and
``env.spec.max_episode_steps`` reports it. At an episode's end ``info["is_success"]`` says whether the goal was
reached (SB3's ``rollout/success_rate``). ``info`` also carries ``position``, ``yaw``, ``goal``,
``dist_to_goal``, ``angle_to_goal``, ``in_lidar_zone``, ``in_camera_zone``, ``in_goal_zone``, ``steps``, and
the ground truth of denial: ``lidar_denied_by``, ``camera_denied_by`` and ``goal_denied_by``, the name of the
effect acting on each environment's sensor this step (``""`` when none).

## Arguments

Every field of :class:`deniednav.envs.config.EnvConfig` is a keyword argument: ``map`` (``"td3"``,
``"empty"`` or a TOML / YAML file), ``goal`` (``"random"`` / ``"static"``), ``goal_position``,
``lidar_zone``, ``camera_zone`` and ``goal_zone`` (zone side in metres, 0 = none; the goal zone perturbs the
goal distance and angle, GNSS-denied), ``zone_placement`` (``"random"`` / ``"static"``), ``zone_center``,
``lidar_effect`` (``"gaussian"``, the reference, ``"range_gaussian"``, ``"dropout"``, ``"spoof"``, ``"freeze"``,
``"delay"``), ``camera_effect`` (``"blackout"``, the reference, ``"gaussian"``, ``"random_erase"``, ``"blur"``,
``"brightness_contrast"``, ``"jpeg"``, ``"freeze"``, ``"delay"``), ``goal_effect`` (``"goal_noise"``,
``"goal_freeze"``), each optionally with parameters, ``"dropout(probability=0.3)"`` (see docs/denial.md),
``health_flags`` (append a 0/1 flag per sensor to the vector, 1 while it is denied),
``image_size``, ``max_steps``, ``dt`` (0.4 s), ``goal_reference``, and more, and ``profile``: ``"reference"``
(the default: ``dt=0.4``, ``goal_reference="previous_pose"``) or ``"strict"`` (``dt=0.2``, ``"spawn"``), which
sets those fields, any given beside it winning (docs/fidelity.md). The vector env also
takes ``num_envs`` and ``autoreset_mode`` (gymnasium's ``NEXT_STEP`` by default, or ``SAME_STEP``);
both take ``render_mode="rgb_array"`` for a picture: the map from above, beside the camera's image for the
camera and fusion modalities.

## Version History

* v0: first version, the task of the reference benchmark.
"""
