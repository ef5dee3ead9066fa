"""The ``slow`` marker: the tests that train (SB3, sheeprl), run a suite or Ray, or run DreamerV3.

They are marked here, by test module and by test name, so that the test files keep to what they test.
``pytest -m "not slow"`` runs the rest in a few minutes; ``pytest tests`` (the README's command) runs everything.
A test that starts training belongs in these tables; a name here that its module no longer has is an error.
"""

from __future__ import annotations

from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

SLOW_MODULES: dict[str, tuple[str, ...]] = {
    "training/test_train_algorithms.py": (),
    "training/test_train_runs.py": (
        "test_refuses_a_foreign_directory_and_resume_of_nothing",
        "test_cuda_without_a_gpu_is_refused_before_writing",
    ),
    "training/test_run_safety.py": (
        "test_force_refuses_a_hand_made_directory_and_deletes_nothing",
        "test_a_new_run_into_a_locked_directory_is_refused",
    ),
    "training/test_model_files.py": (),
    "training/test_replay_files.py": (),
    "training/test_evaluate.py": ("test_a_policy_object_is_evaluated_like_a_run",),
    "training/test_train_dreamer.py": (
        "test_refuses_sheeprl_option_off_the_allowlist_before_writing",
        "test_cli_errors_before_anything_is_written",
    ),
    "suites/test_run_suite.py": (),  # a suite of tiny runs, on local workers and on a Ray cluster
}
"""Modules whose tests train, except the named ones (refusals found before any training starts)."""

SLOW_TESTS: dict[str, tuple[str, ...]] = {
    "training/test_curriculum.py": (
        "test_training_grows_the_zones_to_full_size",
        "test_a_delayed_curriculum_trains_as_the_clean_run_until_it_starts",
    ),
    "suites/test_identity.py": (
        "test_an_edited_evaluation_or_budget_runs_again_and_the_report_shows_its_records",
        "test_a_directory_with_another_jobs_id_is_not_reused",
        "test_an_edited_run_config_or_evaluation_spec_runs_the_job_again",
        "test_a_map_file_is_found_from_the_suite_file_and_known_by_its_content",
        "test_a_store_of_the_base_commit_reuses_exactly_the_unchanged_jobs",
        "test_a_corrupt_store_file_says_how_to_recover_and_the_store_is_kept",
        "test_an_old_store_s_own_report_is_replaced_and_other_files_are_kept",
        "test_run_exits_non_zero_when_its_report_cannot_be_written",
    ),
    "agents/test_dreamer_config.py": ("test_resume_of_a_config_yaml_with_an_option_that_runs_code_is_refused",),
    "training/test_hp_kwargs.py": ("test_ppo_with_gsde_trains_saves_and_reloads",),
}
"""Single tests that train (or run a suite) in modules of otherwise fast tests."""


def is_slow(module: str, name: str) -> bool:
    """Whether the test ``name`` (without its parameters) of the test module ``module`` (relative to tests/) is
    slow."""
    if module in SLOW_MODULES:
        return name not in SLOW_MODULES[module]
    return name in SLOW_TESTS.get(module, ())


def pytest_configure(config: pytest.Config) -> None:
    """A module the tables name must exist: a renamed or deleted test file would otherwise lose its marker."""
    missing = [module for module in (*SLOW_MODULES, *SLOW_TESTS) if not (TESTS / module).is_file()]
    if missing:
        raise pytest.UsageError(f"tests/conftest.py names test modules that do not exist: {missing}")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    checked: set[str] = set()
    for item in items:
        if not isinstance(item, pytest.Function):
            continue
        module = item.path.resolve().relative_to(TESTS).as_posix()
        if module not in checked:
            checked.add(module)
            names = (*SLOW_MODULES.get(module, ()), *SLOW_TESTS.get(module, ()))
            missing = [name for name in names if not hasattr(item.module, name)]
            if missing:
                raise pytest.UsageError(f"tests/conftest.py names tests that {module} does not have: {missing}")
        if is_slow(module, item.originalname):
            item.add_marker(pytest.mark.slow)
