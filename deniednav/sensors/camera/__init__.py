"""The forward camera: a column ray caster that draws every obstacle over its height range (SPEC 3.2, 1.4).

Every obstacle is a vertical extrusion, so one ray per image column, cast in the floor plane, finds all that
column can see: each front-facing box edge or circle the ray crosses covers one run of rows (its side face,
plus its top or bottom face when the camera is above or below the obstacle). Taken near to far, each hit
keeps the rows no nearer hit covers (a 2 m wall shows above a 1 m wall in front of it; the table top floats
above the floor with its legs below). The goal sphere, the only surface that is not an extrusion, is cut
into row runs per column from a quadratic and depth tested against those runs and the floor.

The work per image, one kernel call for the whole batch, single-threaded, one module per phase:

1. :mod:`.collect`: obstacles outer, only the columns inside each one's projected interval inner (back
   faces culled, edges clipped at the near plane); hits go into a fixed per-column list sorted by inverse
   depth.
2. :mod:`.pieces` and :mod:`.shade`: each column's visible runs become row events ("from row r on, column c
   shows colour v", or floor / background, :mod:`.events`); material patterns are cut into runs too (mortar
   lines are a pixel or two high and are kept as single pixels instead). :mod:`.goal` adds the goal layer.
3. :mod:`.sweep`: rows top to bottom; apply the row's events to the current row, then one vectorised select
   per row writes it, taking the floor / background grey of that row where no surface is open. Cost grows
   with what is in view (columns x visible runs), not with pixels x obstacles.

:mod:`.render` is the entry point, :mod:`.config` the configuration and optics, :mod:`.bundles` the named
bundles (NamedTuples, compiled to structs) the kernels pass each other.

Conventions: column 0 is the image's left, i.e. the robot's left (+y in the robot frame); row 0 is the top.
The output is RGB (the reference delivered BGR). The ray of column ``c`` is ``(1, k_c)`` in the camera frame
(forward, left), so the ray parameter is the perpendicular depth. The light travels along
``LIGHT_DIRECTION`` (the Gazebo sun convention: downwards).
"""

from deniednav.sensors.camera.config import (
    AMBIENT,
    BACKGROUND_GREY,
    DIFFUSE,
    FALLOFF,
    FLOOR_GREY,
    GOAL_RGB,
    LIGHT_DIRECTION,
    MAX_HITS,
    MIN_DISTANCE_SHADE,
    NEAR,
    CameraConfig,
)
from deniednav.sensors.camera.render import render_camera

__all__ = [
    "AMBIENT",
    "BACKGROUND_GREY",
    "DIFFUSE",
    "FALLOFF",
    "FLOOR_GREY",
    "GOAL_RGB",
    "LIGHT_DIRECTION",
    "MAX_HITS",
    "MIN_DISTANCE_SHADE",
    "NEAR",
    "CameraConfig",
    "render_camera",
]
