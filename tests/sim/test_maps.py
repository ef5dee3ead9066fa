import math

import numpy as np
import pytest

from deniednav.sim.geometry import free_points
from deniednav.sim.maps import MapError, builtin_maps, load_map, parse_map


def minimal(**overrides):
    data = {
        "name": "tiny",
        "spawn_bounds": [-2.0, 2.0, -2.0, 2.0],
        "box": [{"name": "w", "center": [0.0, 1.9], "size": [4.0, 0.1], "z": [0.0, 1.0], "material": "wood"}],
    }
    data.update(overrides)
    return data


def test_builtin_maps_load():
    assert builtin_maps() == ["empty", "td3"]
    td3 = load_map("td3")
    assert len(td3.boxes) == 20 and len(td3.circles) == 5 and len(td3.keepout) == 11
    empty = load_map("empty")
    assert len(empty.boxes) == 4 and empty.keepout == ()


def test_td3_walls_match_spec():
    td3 = load_map("td3")
    wall_n = next(b for b in td3.boxes if b.name == "wall_n")
    assert wall_n.center == (0.001, 5.425) and (wall_n.length, wall_n.thickness) == (11.0, 0.15)
    table = next(b for b in td3.boxes if b.name == "table_top")
    assert (table.z0, table.z1) == (0.985, 1.015)
    assert math.isinf(td3.keepout[-1].x0)


def test_empty_inner_faces_at_4_95():
    east = next(b for b in load_map("empty").boxes if b.name == "wall_e")
    xs = east.corners()[:, 0]
    assert xs.min() == pytest.approx(4.95) and xs.max() == pytest.approx(5.05)


def test_free_points_respect_keepout_and_bounds():
    td3 = load_map("td3")
    assert not free_points(td3, np.array([-2.0]), np.array([2.0]))[0]  # inside the cross's keep-out
    assert free_points(td3, np.array([0.0]), np.array([0.0]))[0]
    assert not free_points(td3, np.array([4.6]), np.array([0.0]))[0]  # outside [-4.5, 4.5]
    assert free_points(td3, np.array([4.5]), np.array([4.5]))[0]  # on the bound is allowed


def test_clearance_rule_when_no_keepout_list():
    m = parse_map(minimal(clearance=0.5))
    assert m.keepout is None
    free = free_points(m, np.array([0.0, 0.0]), np.array([1.4, 1.3]))
    assert free.tolist() == [False, True]  # the wall's face is at y = 1.85


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"box": [{"center": [0, 0], "size": [1, -1], "z": [0, 1], "material": "wood"}]}, "size"),
        ({"box": [{"center": [0, 0], "size": [1, 1], "z": [0, 1], "material": "gold"}]}, "unknown material 'gold'"),
        ({"box": [{"center": [0, 0], "size": [1, 1], "z": [0, 1]}]}, "box #0.*: material is required; one of"),
        ({"box": [{"center": [0, 0], "size": [1, 1], "z": [1, 0.5], "material": "wood"}]}, "z must be"),
        ({"circle": [{"center": [0, 0], "radius": 0, "z": [0, 1], "material": "red"}]}, "radius"),
        ({"colour": "blue"}, "unknown key"),
        ({"keepout": [{"x": [-9, 9], "y": [-9, 9]}]}, "no free space"),
        ({"spawn_bounds": [1, -1, 0, 1]}, "spawn_bounds"),
    ],
)
def test_invalid_maps_name_the_entry(change, message):
    with pytest.raises(MapError, match=message):
        parse_map(minimal(**change), source="bad.toml")


def test_load_map_from_files(tmp_path):
    toml = tmp_path / "mine.toml"
    toml.write_text(
        'spawn_bounds = [-2.0, 2.0, -2.0, 2.0]\n[[circle]]\nname = "pole"\ncenter = [0.0, 0.0]\nradius = 0.2\n'
        'z = [0.0, 1.0]\nmaterial = "grey"\n'
    )
    assert load_map(toml).circles[0].name == "pole"
    yaml_file = tmp_path / "mine.yaml"
    yaml_file.write_text(
        "spawn_bounds: [-2, 2, -2, 2]\ncircle:\n  - {center: [0, 0], radius: 0.2, z: [0, 1], material: grey}\n"
    )
    assert load_map(yaml_file).circles[0].radius == 0.2
    broken = tmp_path / "broken.toml"
    broken.write_text("spawn_bounds = [")
    with pytest.raises(MapError, match="cannot be parsed"):
        load_map(broken)
    with pytest.raises(MapError, match="neither a built-in map"):
        load_map("nowhere")
    with pytest.raises(MapError, match="does not exist"):
        load_map(tmp_path / "missing.toml")


def test_numpy_numbers_are_numbers_in_a_map():
    m = parse_map(
        {
            "spawn_bounds": [np.int64(-2), 2, np.float32(-2.0), 2.0],
            "circle": [
                {"center": [np.int64(1), 0.0], "radius": np.float32(0.25), "z": [0, np.int64(1)], "material": "grey"}
            ],
        }
    )
    assert m.spawn_bounds.x0 == -2.0 and type(m.spawn_bounds.x0) is float and m.circles[0].radius == 0.25
    with pytest.raises(MapError, match="must be a number"):
        parse_map({"spawn_bounds": [True, 2, -2, 2]})
