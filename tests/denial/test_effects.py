"""The effect library: each effect changes only the rows inside (in place, on a copy here) and has the statistics
its parameters say; freeze and delay return the right earlier readings; bad parameters are named."""

import re

import numpy as np
import pytest

from deniednav.denial.context import Context
from deniednav.denial.effect_params import (
    PRESETS,
    Blackout,
    Blur,
    BrightnessContrast,
    CameraGaussian,
    Delay,
    Dropout,
    Freeze,
    GoalNoise,
    Jpeg,
    RandomErase,
    RangeGaussian,
    Spoof,
    preset,
)
from deniednav.denial.history import History
from deniednav.denial.registry import EFFECTS, REGISTRY, apply_effect, effect, effect_params, names, preset_effects
from deniednav.denial.zones import severity
from deniednav.sensors.kinds import SENSORS
from deniednav.sim.rng import seed_streams

N = 8
INSIDE = np.array([True, False, True, False, False, True, False, True])
MAX_RANGE = 10.0


def streams(n=N, seed=0):
    return np.array([seed_streams(seed + i)["sensor"] for i in range(n)], dtype=np.uint64)


def applied(sensor, name, params, readings, inside, stream, history=None, sev=None):
    """The effect, as the environment applies it (in place), on a copy of ``readings``."""
    out = readings.copy()
    context = Context(stream=stream, envs=np.arange(len(out)), severity=sev, history=history, max_range=MAX_RANGE)
    apply_effect(sensor, name, params, out, inside, context)
    return out


def freeze(readings, inside, history, index, sensor="lidar"):
    out = readings.copy()
    apply_effect(sensor, "freeze", Freeze(), out, inside, Context(streams(len(out)), index, history=history))
    return out


def delay(readings, inside, history, index, steps):
    out = readings.copy()
    apply_effect("lidar", "delay", Delay(steps), out, inside, Context(streams(len(out)), index, history=history))
    return out


@pytest.fixture
def lidar():
    return np.random.default_rng(0).uniform(0.3, MAX_RANGE, (N, 20))


@pytest.fixture
def images():
    return np.random.default_rng(1).integers(0, 256, (N, 24, 32, 3), dtype=np.uint8)


LIDAR = {
    "dropout": lambda r, s: applied("lidar", "dropout", Dropout(0.5), r, INSIDE, s),
    "spoof": lambda r, s: applied("lidar", "spoof", Spoof(0.2, 3, 9), r, INSIDE, s),
    "range_gaussian": lambda r, s: applied("lidar", "range_gaussian", RangeGaussian(1.0), r, INSIDE, s),
}
CAMERA = {
    "blackout": lambda x, s: applied("camera", "blackout", Blackout(), x, INSIDE, s),
    "gaussian": lambda x, s: applied("camera", "gaussian", CameraGaussian(40.0), x, INSIDE, s, sev=np.ones(N)),
    "random_erase": lambda x, s: applied("camera", "random_erase", RandomErase(0.2, 7), x, INSIDE, s),
    "blur": lambda x, s: applied("camera", "blur", Blur(1.5), x, INSIDE, s),
    "brightness_contrast": lambda x, s: applied(
        "camera", "brightness_contrast", BrightnessContrast(0.2, 0.5), x, INSIDE, s
    ),
    "jpeg": lambda x, s: applied("camera", "jpeg", Jpeg(5), x, INSIDE, s),
}


@pytest.mark.parametrize("name", sorted(LIDAR))
def test_lidar_effects_touch_only_the_rows_inside(name, lidar):
    before, stream = lidar.copy(), streams()
    out = LIDAR[name](lidar, stream)
    np.testing.assert_array_equal(lidar, before)  # the input is not modified
    np.testing.assert_array_equal(out[~INSIDE], before[~INSIDE])  # bit-identical outside
    assert all(not np.array_equal(out[i], before[i]) for i in np.flatnonzero(INSIDE))
    fresh = streams()
    assert (stream[~INSIDE] == fresh[~INSIDE]).all()  # the streams of the rows outside did not move


@pytest.mark.parametrize("name", sorted(CAMERA))
def test_camera_effects_touch_only_the_rows_inside(name, images):
    before, stream = images.copy(), streams()
    out = CAMERA[name](images, stream)
    assert out.dtype == np.uint8 and out.shape == images.shape
    np.testing.assert_array_equal(images, before)
    np.testing.assert_array_equal(out[~INSIDE], before[~INSIDE])
    assert all(not np.array_equal(out[i], before[i]) for i in np.flatnonzero(INSIDE))
    assert (stream[~INSIDE] == streams()[~INSIDE]).all()


def test_stochastic_effects_repeat_with_the_same_streams(lidar, images):
    for name, fn in LIDAR.items():
        np.testing.assert_array_equal(fn(lidar, streams()), fn(lidar, streams()), err_msg=name)
    for name, fn in CAMERA.items():
        np.testing.assert_array_equal(fn(images, streams()), fn(images, streams()), err_msg=name)


def test_dropout_drops_the_given_share_of_sectors():
    readings = np.full((2000, 20), 1.0)
    out = applied("lidar", "dropout", Dropout(0.3), readings, np.ones(2000, bool), streams(2000))
    share = (out == MAX_RANGE).mean()
    assert abs(share - 0.3) < 4 * np.sqrt(0.3 * 0.7 / out.size)
    assert set(np.unique(out)) == {1.0, MAX_RANGE}


def test_spoof_puts_a_phantom_in_its_sectors_only(lidar):
    out = applied("lidar", "spoof", Spoof(0.2, 3, 9), lidar, INSIDE, streams())
    np.testing.assert_array_equal(out[INSIDE][:, 3:10], np.minimum(lidar[INSIDE][:, 3:10], 0.2))
    np.testing.assert_array_equal(out[INSIDE][:, :3], lidar[INSIDE][:, :3])
    np.testing.assert_array_equal(out[INSIDE][:, 10:], lidar[INSIDE][:, 10:])


def test_camera_gaussian_noise_has_its_std_scaled_by_severity():
    grey = np.full((4, 64, 64, 3), 128, np.uint8)
    sev = np.array([1.0, 0.5, 0.0, 0.25])
    out = applied("camera", "gaussian", CameraGaussian(20.0), grey, np.ones(4, bool), streams(4), sev=sev)
    stds = (out.astype(float) - 128).reshape(4, -1).std(axis=1)
    np.testing.assert_allclose(stds, 20.0 * sev, atol=0.6)  # 12,288 draws per image; rounding adds 1/12
    assert abs((out[0].astype(float) - 128).mean()) < 0.5


def test_zone_severity_is_one_at_the_centre_and_zero_at_the_edge():
    positions = np.array([[0.0, 0.0], [0.75, 0.0], [0.0, -1.5], [2.0, 2.0], [0.75, 0.75]])
    np.testing.assert_allclose(severity(positions, np.zeros((5, 2)), 3.0), [1.0, 0.5, 0.0, 0.0, 0.5])


def test_random_erase_covers_its_fraction_in_one_rectangle():
    white = np.full((N, 40, 40, 3), 255, np.uint8)
    out = applied("camera", "random_erase", RandomErase(0.25, 0), white, INSIDE, streams())
    for i in np.flatnonzero(INSIDE):
        rows, cols = np.nonzero(out[i, :, :, 0] == 0)
        assert len(rows) == 400  # 20 x 20 of 40 x 40
        assert rows.max() - rows.min() == 19 and cols.max() - cols.min() == 19
    tops = {int(np.nonzero(out[i, :, :, 0] == 0)[0].min()) for i in np.flatnonzero(INSIDE)}
    assert len(tops) > 1  # placed at random


def test_brightness_contrast_follows_its_formula(images):
    out = applied("camera", "brightness_contrast", BrightnessContrast(0.1, 0.5), images, INSIDE, streams())
    x = images[INSIDE].astype(np.float64) / 255
    expected = np.floor(np.clip((x - 0.5) * 0.5 + 0.6, 0, 1) * 255 + 0.5)
    np.testing.assert_allclose(out[INSIDE], expected, atol=1)
    flat = applied("camera", "brightness_contrast", BrightnessContrast(0.0, 0.0), images, INSIDE, streams())
    assert (flat[INSIDE] == 128).all()


def test_blur_keeps_a_flat_image_and_smooths_an_edge():
    edge = np.zeros((1, 16, 16, 3), np.uint8)
    edge[:, :, 8:] = 255
    out = applied("camera", "blur", Blur(2.0), edge, np.ones(1, bool), streams(1))
    assert out[0, 8, 0, 0] == 0 and out[0, 8, 15, 0] == 255  # far from the edge: unchanged
    assert 0 < out[0, 8, 7, 0] < 128 < out[0, 8, 8, 0] < 255  # across it: a ramp
    flat = np.full((1, 16, 16, 3), 77, np.uint8)
    np.testing.assert_array_equal(applied("camera", "blur", Blur(3.0), flat, np.ones(1, bool), streams(1)), flat)


def test_jpeg_artefacts_grow_as_quality_falls(images):
    jpegs = [applied("camera", "jpeg", Jpeg(q), images, INSIDE, streams()) for q in (95, 50, 5)]
    errors = [np.abs(out[INSIDE].astype(float) - images[INSIDE]).mean() for out in jpegs]
    assert errors[0] < errors[1] < errors[2]


def test_goal_noise_statistics_and_wrapping():
    n = 4000
    d, a = np.full(n, 5.0), np.full(n, 3.0)
    goal = np.stack([d, a], axis=1)
    nd, na = applied("goal", "goal_noise", GoalNoise(0.5, 0.4), goal, np.ones(n, bool), streams(n)).T
    assert abs(nd.std() - 0.5) < 0.03 and abs(nd.mean() - 5.0) < 0.03
    assert ((na >= -np.pi) & (na < np.pi)).all() and (na < 0).any()  # 3 rad + noise wraps past pi
    wrapped = np.angle(np.exp(1j * (na - 3.0)))
    assert abs(wrapped.std() - 0.4) < 0.03
    np.testing.assert_array_equal(goal[:, 0], 5.0)  # input untouched
    same, _ = applied("goal", "goal_noise", GoalNoise(0.5, 0.4), goal, np.zeros(n, bool), streams(n)).T
    np.testing.assert_array_equal(same, d)


def test_freeze_and_delay_return_the_readings_of_the_right_earlier_step():
    n, steps = 3, 12
    history = History(n, (20,), np.float64, keep=6)
    inside_at = {0: range(4, 9), 1: range(0), 2: range(2, 12)}
    for t in range(steps):
        clean = np.full((n, 20), float(t)) + np.arange(n)[:, None] * 100
        inside = np.array([t in inside_at[i] for i in range(n)])
        history.push(np.arange(n), clean, inside, np.full(n, t == 0))
        frozen, late = freeze(clean, inside, history, np.arange(n)), delay(clean, inside, history, np.arange(n), 3)
        for i in range(n):
            base = i * 100
            if inside[i]:
                assert frozen[i, 0] == base + min(inside_at[i]) - 1  # the last step outside
                assert late[i, 0] == base + max(t - 3, 0)
            else:
                assert frozen[i, 0] == late[i, 0] == base + t  # outside: the clean reading itself


def test_history_resets_a_new_episode_to_its_first_reading():
    history = History(2, (1,), np.float64, keep=5)
    for t in range(6):
        history.push(np.arange(2), np.full((2, 1), float(t)), np.zeros(2, bool), np.array([t == 0, t in (0, 4)]))
    np.testing.assert_array_equal(history.delayed(3, np.arange(2))[:, 0], [2.0, 4.0])  # env 1 restarted at t = 4
    with pytest.raises(ValueError, match="more than the 5 kept"):
        history.delayed(6, np.arange(2))


def test_each_history_keeps_only_what_its_effect_reads():
    ring_only = History(2, (1,), np.float64, keep=3, clean=False)
    with pytest.raises(ValueError, match="keeps no clean reading"):
        freeze(np.zeros((2, 1)), np.ones(2, bool), ring_only, np.arange(2))
    last_only = History(2, (1,), np.float64, keep=0)
    last_only.push(np.arange(2), np.ones((2, 1)), np.zeros(2, bool), np.ones(2, bool))
    with pytest.raises(ValueError, match="more than the 0 kept"):
        delay(np.zeros((2, 1)), np.ones(2, bool), last_only, np.arange(2), 1)
    np.testing.assert_array_equal(freeze(np.zeros((2, 1)), np.ones(2, bool), last_only, np.arange(2)), 1.0)


def test_history_of_a_subset_of_rows_leaves_the_others_alone():
    history = History(3, (1,), np.float64, keep=4)
    history.push(np.arange(3), np.zeros((3, 1)), np.zeros(3, bool), np.ones(3, bool))
    history.push(np.array([2]), np.full((1, 1), 5.0), np.zeros(1, bool), np.zeros(1, bool))
    np.testing.assert_array_equal(history.delayed(1, np.arange(3))[:, 0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(history.last_clean[:, 0], [0.0, 0.0, 5.0])
    np.testing.assert_array_equal(history.age, [0, 0, 1])


def test_camera_freeze_works_on_images(images):
    history = History(N, images.shape[1:], np.uint8, keep=4)
    rows = np.arange(N)
    history.push(rows, images, np.zeros(N, bool), np.ones(N, bool))
    later = 255 - images
    history.push(rows, later, INSIDE, np.zeros(N, bool))
    out = freeze(later, INSIDE, history, rows, sensor="camera")
    np.testing.assert_array_equal(out[INSIDE], images[INSIDE])
    np.testing.assert_array_equal(out[~INSIDE], later[~INSIDE])


@pytest.mark.parametrize(
    "sensor, name, values, message",
    [
        ("lidar", "dropout", {"probability": 1.5}, "probability must be a number in [0, 1], got 1.5"),
        ("lidar", "delay", {"steps": 60}, "steps must be at most 50"),
        ("lidar", "delay", {"steps": 0}, "steps must be an integer >= 1"),
        ("lidar", "spoof", {"distance": 0}, "distance must be a number in (0, ∞)"),
        ("lidar", "spoof", {"first": 5, "last": 2}, "last must be an integer >= 5"),
        ("camera", "gaussian", {"std": -1}, "std must be a number in [0, ∞), got -1"),
        ("camera", "jpeg", {"quality": 101}, "quality must be an integer in [1, 100]"),
        ("camera", "random_erase", {"fraction": 0}, "fraction must be a number in (0, 1]"),
        ("camera", "blur", {"radius": 2}, "unknown parameter(s) of the camera effect 'blur' ['radius']"),
        ("goal", "goal_noise", {"angle_std": -0.1}, "angle_std must be a number in [0, ∞)"),
        ("camera", "fog", {}, "unknown camera effect 'fog'; choose one of"),
        ("sonar", "ping", {}, "unknown sensor 'sonar'"),
    ],
)
def test_bad_parameters_are_named(sensor, name, values, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        effect_params(sensor, name, values)


def test_every_effect_has_defaults_and_the_presets_build():
    for sensor in SENSORS:
        for name in names(sensor):
            effect_params(sensor, name)
    built = {name: preset_effects(name) for name in PRESETS}
    assert built["glass_walls"]["lidar"] == ("dropout", Dropout(0.7))
    assert set(built["fog"]) == {"camera", "lidar"}
    with pytest.raises(ValueError, match="unknown denial preset 'smog'"):
        preset("smog")


def test_the_registry_has_one_record_per_sensor_and_name():
    assert len(REGISTRY) == len(EFFECTS) == 16
    assert names("lidar") == ("gaussian", "range_gaussian", "dropout", "spoof", "freeze", "delay")
    assert set(names("goal")) == {"goal_noise", "goal_freeze"}
    assert effect("camera", "blur").params is Blur and effect("goal", "goal_noise").params is GoalNoise
    remembering = {(e.sensor, e.name) for e in EFFECTS if e.remembers}
    assert {name for _, name in remembering} == {"freeze", "delay", "goal_freeze"}
    assert all(e.params in (Freeze, Delay) for e in EFFECTS if e.remembers)
    with pytest.raises(ValueError, match=re.escape("unknown lidar effect 'blur'; choose one of ['delay', 'dropout'")):
        apply_effect("lidar", "blur", Blur(), np.zeros((1, 20)), np.ones(1, bool), Context(streams(1), np.arange(1)))


def test_goal_freeze_repeats_the_stacked_goal_vector_from_outside():
    history = History(2, (2,), np.float64, keep=0)
    rows = np.arange(2)
    history.push(rows, np.array([[5.0, 0.5], [6.0, -0.5]]), np.zeros(2, bool), np.ones(2, bool))
    now = np.array([[1.0, 2.0], [3.0, 1.0]])
    history.push(rows, now, np.array([True, False]), np.zeros(2, bool))
    out = applied("goal", "goal_freeze", Freeze(), now, np.array([True, False]), streams(2), history)
    np.testing.assert_array_equal(out, [[5.0, 0.5], [3.0, 1.0]])
    np.testing.assert_array_equal(applied("goal", "goal_freeze", Freeze(), now, np.ones(2, bool), streams(2)), now)
