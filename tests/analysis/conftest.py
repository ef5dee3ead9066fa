"""Shared results directories, written once per test session (they are only read)."""

from pathlib import Path

import pytest

from .fake_records import CAMERA_EMPTY, LIDAR_STUDY, LR_STUDY, write_study


@pytest.fixture(scope="session")
def lidar_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three Lidar policies (ppo and td3 trained clean, ppo trained on 3x3 zones), two eval zones each."""
    return write_study(tmp_path_factory.mktemp("lidar"), LIDAR_STUDY)


@pytest.fixture(scope="session")
def full_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The Lidar study, a learning-rate study and a camera policy on the empty map."""
    return write_study(tmp_path_factory.mktemp("full"), (*LIDAR_STUDY, *LR_STUDY, CAMERA_EMPTY))
