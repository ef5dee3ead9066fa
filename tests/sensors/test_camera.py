import math

import numpy as np
import pytest

from deniednav.sensors.camera import BACKGROUND_GREY, CameraConfig, render_camera
from deniednav.sim.geometry import compile_map, free_points
from deniednav.sim.maps import load_map, parse_map

CONFIG = CameraConfig()
FAR_GOAL = np.array([[100.0, 100.0]])  # outside every map: the sphere never shows


def td3():
    return compile_map(load_map("td3"))


def custom(boxes=(), circles=()):
    """A map of the given boxes (centre, yaw_deg, size, z, material) and circles (centre, radius, z, material)."""
    data = {
        "name": "test",
        "spawn_bounds": [-8.0, 8.0, -8.0, 8.0],
        "keepout": [],
        "box": [
            {"name": f"b{i}", "center": list(c), "yaw_deg": yaw, "size": list(s), "z": list(z), "material": m}
            for i, (c, yaw, s, z, m) in enumerate(boxes)
        ],
        "circle": [
            {"name": f"c{i}", "center": list(c), "radius": r, "z": list(z), "material": m}
            for i, (c, r, z, m) in enumerate(circles)
        ],
    }
    return compile_map(parse_map(data))


def render(geometry, pose, goal=None, config=CONFIG):
    goals = FAR_GOAL if goal is None else np.array([goal], dtype=float)
    return render_camera(geometry, np.array([pose], dtype=float), goals, config)[0]


def magenta(img):
    return (img[..., 1] == 0) & (img[..., 0] > 150) & (img[..., 2] > 150)


def is_red(img):
    return (img[..., 0].astype(int) > 2 * img[..., 1]) & (img[..., 0] > 40) & (img[..., 2] < 100)


def is_grey_material(img):  # the "grey" material is slightly blue; floor and background are exactly grey
    return img[..., 2].astype(int) > img[..., 0]


def is_plain_grey(img):
    return (img[..., 0] == img[..., 1]) & (img[..., 1] == img[..., 2])


def test_shape_dtype_and_determinism():
    poses = np.array([[0.0, 0.0, 0.3], [-2.5, -0.5, math.pi], [1.0, 4.0, 0.0]])
    goals = np.array([[3.0, 0.0], [-4.0, -0.5], [3.0, 4.0]])
    a = render_camera(td3(), poses, goals, CONFIG)
    assert a.shape == (3, 160, 160, 3) and a.dtype == np.uint8
    b = render_camera(td3(), poses, goals, CONFIG, out=np.zeros_like(a))
    assert np.array_equal(a, b)
    assert np.array_equal(render_camera(td3(), poses[1:2], goals[1:2], CONFIG)[0], a[1])  # no batch coupling
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50  # textures and shading, not flat fills


@pytest.mark.parametrize("size", [(8, 8), (64, 32), (32, 64), (37, 53)])
def test_custom_sizes(size):
    config = CameraConfig(height=size[0], width=size[1])
    img = render(td3(), [0.0, 0.0, 0.0], [3.0, 0.0], config)
    assert img.shape == (size[0], size[1], 3)
    assert img[0].min() > 0 and img[-1].min() > 0  # every row written


@pytest.mark.parametrize("field, value", [("height", 7), ("width", 0), ("hfov", math.pi), ("max_depth", 0.0)])
def test_invalid_config_is_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        CameraConfig(**{field: value})


def test_bad_shapes_are_rejected():
    with pytest.raises(ValueError, match="poses"):
        render_camera(td3(), np.zeros((2, 2)), np.zeros((2, 2)), CONFIG)
    with pytest.raises(ValueError, match="out"):
        render_camera(td3(), np.zeros((1, 3)), np.zeros((1, 2)), CONFIG, out=np.zeros((1, 8, 8, 3), np.uint8))


def test_goal_in_view_is_magenta_and_centred():
    img = render(compile_map(load_map("empty")), [-3.0, 0.0, 0.0], [0.0, 0.0])
    mask = magenta(img)
    assert mask.sum() > 100
    cols = np.nonzero(mask.any(0))[0]
    assert abs((cols.min() + cols.max()) / 2 - 79.5) <= 1
    rows = np.nonzero(mask.any(1))[0]
    assert rows.max() > 80 > rows.min()  # centre 0.07 m below the camera: straddles the horizon


def test_goal_is_cut_by_the_floor():
    img = render(compile_map(load_map("empty")), [-3.0, 0.0, 0.0], [0.0, 0.0])
    rows = np.nonzero(magenta(img)[:, 80])[0]
    # The lowest ray that sees the sphere passes through its nearest point on the floor.
    r, gh, d = CONFIG.goal_radius, CONFIG.goal_height, 3.0 - CONFIG.mount_offset
    y = -CONFIG.mount_height / ((d - math.sqrt(r * r - gh * gh)) * math.tan(CONFIG.vfov / 2))
    assert rows.max() == math.floor((1 - y) * 80 - 0.5)
    assert np.all(np.diff(rows) == 1)


def test_goal_in_front_of_a_patterned_wall_is_whole():
    wall = custom(boxes=[((1.2, 0.0), 90.0, (4.0, 0.2), (0.0, 2.0), "bricks")])
    img = render(wall, [-0.5, 0.0, 0.0], [0.3, 0.0])
    mask = magenta(img)
    assert mask.sum() > 500
    for c in np.nonzero(mask.any(0))[0]:  # one run per column: no mortar line drawn across the goal
        rows = np.nonzero(mask[:, c])[0]
        assert np.all(np.diff(rows) == 1)


@pytest.mark.parametrize(
    "material, courses, joints", [("bricks", 0.12, True), ("tiles", 0.25, True), ("red", 0, False)]
)
def test_near_walls_show_their_pattern(material, courses, joints):
    wall = custom(boxes=[((1.5, 0.0), 90.0, (4.0, 0.2), (0.0, 1.0), material)])
    img = render(wall, [0.0, 0.0, 0.0]).astype(int)
    column = img[:, 80]
    wall_rows = np.nonzero(~is_plain_grey(img[:, 80]))[0]
    lum = column[wall_rows].sum(1)
    light = lum > np.median(lum) + 40 if material == "bricks" else lum < np.median(lum) - 40  # mortar or grout
    runs = np.count_nonzero(np.diff(light.astype(int)) == 1) + light[0]
    assert runs == pytest.approx(1.0 / courses if courses else 0, abs=1.5)  # one line per course boundary
    across = [np.ptp(img[r, 20:140].sum(1)) for r in wall_rows[:: max(len(wall_rows) // 6, 1)]]
    assert (max(across) > 40) == joints  # joints along rows of the wall


def test_goal_behind_the_robot_or_behind_a_wall_is_not_drawn():
    empty = compile_map(load_map("empty"))
    assert not magenta(render(empty, [-3.0, 0.0, math.pi], [0.0, 0.0])).any()
    wall = custom(boxes=[((-1.5, 0.0), 90.0, (3.0, 0.2), (0.0, 2.0), "wood")])
    assert not magenta(render(wall, [-3.0, 0.0, 0.0], [0.0, 0.0])).any()
    assert not magenta(render(td3(), [-0.5, 1.8, 0.0], [-3.5, 1.8])).any()  # facing away; cross_v between
    assert not magenta(render(td3(), [-3.5, 2.2, 0.0], [-0.5, 2.2])).any()  # cross_v (1 m) hides it


def test_goal_shows_above_a_low_wall():
    low = custom(boxes=[((-1.5, 0.0), 90.0, (3.0, 0.2), (0.0, 0.4), "red")])
    img = render(low, [-3.0, 0.0, 0.0], [0.0, 0.0])
    mask, red = magenta(img), is_red(img)
    assert mask.any()
    assert np.nonzero(mask[:, 80])[0].max() < np.nonzero(red[:, 80])[0].min()  # only above the wall's top


def test_no_material_looks_like_the_goal():
    geometry = td3()
    m = load_map("td3")
    rng = np.random.default_rng(3)
    xy = rng.uniform(-4.5, 4.5, (400, 2))
    xy = xy[free_points(m, xy[:, 0], xy[:, 1])][:64]
    poses = np.c_[xy, rng.uniform(-math.pi, math.pi, len(xy))]
    imgs = render_camera(geometry, poses, np.repeat(FAR_GOAL, len(xy), 0), CameraConfig(height=64, width=64))
    r, g, b = (imgs[..., i].astype(int) for i in range(3))
    assert not ((r > 100) & (b > 100) & (g < 0.6 * np.minimum(r, b))).any()  # nothing magenta-like
    assert is_red(imgs).any()  # while red surfaces (bricks, the hydrant) are in view


def test_nearer_low_wall_in_front_of_a_taller_far_wall():
    geometry = custom(
        boxes=[((3.0, 0.0), 90.0, (2.0, 0.1), (0.0, 1.0), "red"), ((5.0, 0.0), 90.0, (4.0, 0.1), (0.0, 2.0), "grey")]
    )
    column = render(geometry, [0.0, 0.0, 0.0])[:, 80]
    red, grey, plain = is_red(column), is_grey_material(column), is_plain_grey(column)
    near, far = np.nonzero(red)[0], np.nonzero(grey)[0]
    assert np.all(np.diff(near) == 1) and np.all(np.diff(far) == 1)  # one run each
    assert far.max() == near.min() - 1  # the far wall continues right above the near wall's top row
    assert plain[: far.min()].all() and plain[near.max() + 1 :].all()  # background above, floor below
    # Rows whose centres see each wall's top and the near wall's foot, from the pinhole model.
    tv, depth_near, depth_far = math.tan(CONFIG.vfov / 2), 2.95 - 0.025, 4.95 - 0.025
    assert near.min() == math.ceil((1 - 0.68 / (depth_near * tv)) * 80 - 0.5)
    assert near.max() == math.floor((1 + 0.32 / (depth_near * tv)) * 80 - 0.5)
    assert far.min() == math.ceil((1 - 1.68 / (depth_far * tv)) * 80 - 0.5)


def test_floor_below_and_background_above_the_horizon():
    img = render(custom(boxes=[((-3.0, 0.0), 90.0, (2.0, 0.1), (0.0, 2.0), "red")]), [0.0, 0.0, 0.0])
    assert is_plain_grey(img).all()  # the only wall is behind the camera
    top, bottom = img[:80, :, 0], img[80:, :, 0]
    assert (top == round(BACKGROUND_GREY * 255)).all()
    assert bottom.max() < top.min()
    assert np.all(np.diff(bottom[:, 0].astype(int)) >= 0)  # the floor darkens towards the horizon


def test_left_of_the_robot_is_left_in_the_image():
    geometry = custom(circles=[((3.0, 2.0), 0.3, (0.0, 1.0), "red")])
    red = is_red(render(geometry, [0.0, 0.0, 0.0]))
    cols = np.nonzero(red.any(0))[0]
    assert len(cols) > 3 and cols.max() < 80
    red = is_red(render(geometry, [0.0, 0.0, math.pi / 2]))  # facing +y the same post is on the right
    assert np.nonzero(red.any(0))[0].min() >= 80


def test_wall_straddling_the_camera_plane():
    beside = custom(boxes=[((0.0, 1.0), 0.0, (6.0, 0.1), (0.0, 1.0), "red")])  # from behind to ahead, on the left
    red = is_red(render(beside, [0.0, 0.0, 0.0]))
    assert red.any() and not red[:, 80:].any()
    assert red[:, 0].any()  # it reaches the image's left edge
    behind = custom(boxes=[((-1.0, 0.0), 90.0, (6.0, 0.1), (0.0, 2.0), "red")])  # crosses the line behind
    for yaw in (0.0, 0.4, -0.4):
        assert not is_red(render(behind, [0.0, 0.0, yaw])).any()
    around = custom(boxes=[((0.0, 0.0), 0.0, (2.0, 2.0), (0.0, 0.1), "red")])  # the camera above a low box
    red = is_red(render(around, [0.0, 0.0, 0.0]))
    assert red[-1].all() and not red[:80].any()  # its top fills the bottom rows up to where it ends
    cut = np.nonzero(~red[:, 80])[0].max()  # the box ends 0.975 m ahead, 0.22 m below the camera
    assert cut == pytest.approx(80 + 0.22 / 0.975 / math.tan(CONFIG.vfov / 2) * 80 - 0.5, abs=1.0)


def reference_classes(boxes, circles, pose, goal, config):
    """Brute-force ray tracer: per pixel, which kind of surface is nearest (0 floor/background, 1 red,
    2 grey, 3 goal). Boxes and circles as given to ``custom`` (materials red or grey)."""
    h, w = config.height, config.width
    k = -((np.arange(w) + 0.5) / w * 2 - 1) * math.tan(config.hfov / 2)
    y = (1 - (np.arange(h) + 0.5) / h * 2) * math.tan(config.vfov / 2)
    k, y = np.broadcast_to(k[None, :], (h, w)), np.broadcast_to(y[:, None], (h, w))
    fx, fy = math.cos(pose[2]), math.sin(pose[2])
    cx, cy, cz = pose[0] + config.mount_offset * fx, pose[1] + config.mount_offset * fy, config.mount_height
    dx, dy, dz = fx - k * fy, fy + k * fx, y
    best = np.where(dz < 0, -cz / np.where(dz < 0, dz, -1), np.inf)
    kind = np.zeros((h, w), int)
    with np.errstate(divide="ignore", invalid="ignore"):
        for (bx, by), yaw, (length, thick), (z0, z1), mat in boxes:
            c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
            lo, hi = np.full((h, w), -np.inf), np.full((h, w), np.inf)
            for o, d, half in (
                ((cx - bx) * c + (cy - by) * s, dx * c + dy * s, length / 2),
                (-(cx - bx) * s + (cy - by) * c, -dx * s + dy * c, thick / 2),
                (cz - (z0 + z1) / 2, dz, (z1 - z0) / 2),
            ):
                t0, t1 = (-half - o) / d, (half - o) / d
                lo, hi = np.maximum(lo, np.minimum(t0, t1)), np.minimum(hi, np.maximum(t0, t1))
            hit = (lo <= hi) & (lo > 0) & (lo < best)
            best, kind = np.where(hit, lo, best), np.where(hit, 1 if mat == "red" else 2, kind)
        for (ox, oy), r, (z0, z1), mat in circles:
            a, b = dx * dx + dy * dy, dx * (cx - ox) + dy * (cy - oy)
            disc = b * b - a * ((cx - ox) ** 2 + (cy - oy) ** 2 - r * r)
            t0, t1 = (-b - np.sqrt(disc)) / a, (-b + np.sqrt(disc)) / a
            tz0, tz1 = (z0 - cz) / dz, (z1 - cz) / dz
            lo, hi = np.maximum(t0, np.minimum(tz0, tz1)), np.minimum(t1, np.maximum(tz0, tz1))
            hit = (disc >= 0) & (lo <= hi) & (lo > 0) & (lo < best)
            best, kind = np.where(hit, lo, best), np.where(hit, 1 if mat == "red" else 2, kind)
        sx, sy, sz = goal[0] - cx, goal[1] - cy, config.goal_height - cz
        a, b = dx * dx + dy * dy + dz * dz, dx * sx + dy * sy + dz * sz
        disc = b * b - a * (sx * sx + sy * sy + sz * sz - config.goal_radius**2)
        t = (b - np.sqrt(disc)) / a
        kind = np.where((disc >= 0) & (t > 0) & (t < best), 3, kind)
    return kind


def classes(img):
    kind = np.zeros(img.shape[:2], int)
    kind[is_red(img)] = 1
    kind[is_grey_material(img) & ~is_red(img)] = 2
    kind[magenta(img)] = 3
    return kind


def test_matches_a_brute_force_ray_tracer():
    boxes = [
        ((2.0, 0.5), 20.0, (2.0, 0.15), (0.0, 1.0), "red"),  # a low wall
        ((4.0, -0.5), 80.0, (3.0, 0.15), (0.0, 2.0), "grey"),  # a taller one behind
        ((1.5, -1.2), 0.0, (0.8, 0.5), (0.5, 0.55), "grey"),  # a floating slab (a table top)
        ((1.0, 1.5), 30.0, (0.6, 0.4), (0.0, 0.12), "red"),
    ]  # a low box: its top is in view
    circles = [((3.0, -0.2), 0.2, (0.0, 0.7), "red"), ((1.4, -1.0), 0.03, (0.0, 0.5), "grey")]
    geometry = custom(boxes, circles)
    config = CameraConfig(height=60, width=80)
    rng = np.random.default_rng(0)
    agree = []
    for _ in range(12):
        pose = [rng.uniform(-1.5, 0.5), rng.uniform(-1.0, 1.0), rng.uniform(-0.8, 0.8)]
        goal = [rng.uniform(1.0, 4.5), rng.uniform(-1.5, 1.5)]
        got = classes(render(geometry, pose, goal, config))
        want = reference_classes(boxes, circles, pose, goal, config)
        agree.append(np.mean(got == want))
        assert (got == 3).sum() == pytest.approx((want == 3).sum(), abs=3 + 0.05 * (want == 3).sum())
    assert min(agree) > 0.985 and np.mean(agree) > 0.995


def test_td3_table_floats_above_its_legs():
    img = render(td3(), [-2.6, -0.533, math.pi])[:, 50:110]  # looking west at the table, 1 m away
    r, g, b = (img[..., i].astype(int) for i in range(3))
    wood = (r > b + 30) & (r > g) & (g > b)
    legs = is_grey_material(img)
    top_rows, leg_rows = np.nonzero(wood.sum(1) > 40)[0], np.nonzero(legs.any(1))[0]
    assert len(top_rows) > 5 and len(leg_rows) > 20
    assert leg_rows.min() > top_rows.min() and leg_rows.max() > 80  # legs from under the top to the floor
    gap = (top_rows.max() + leg_rows.max()) // 2
    assert not wood[gap].any()  # below the top: the wall behind, not wood everywhere


def test_td3_hydrant_is_red():
    assert is_red(render(td3(), [-3.0, 3.0, 3 * math.pi / 4])).sum() > 50
