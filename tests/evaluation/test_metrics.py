"""Metrics on hand-made records: SPL, rates per repeat, mean, standard deviation and standard error."""

import math

import numpy as np
import pandas as pd
import pytest

from deniednav.evaluation.metrics import rates_per_repeat, spl, summarize
from deniednav.evaluation.records import CONDITION_KEYS


def records(outcomes_per_repeat, zone=0.0, policy="p"):
    rows = []
    for repeat, outcomes in enumerate(outcomes_per_repeat):
        for j, outcome in enumerate(outcomes):
            row = {k: "x" for k in CONDITION_KEYS}
            row.update(
                policy_id=policy,
                eval_zone=zone,
                repeat=repeat,
                episode=j,
                outcome=outcome,
                steps=10 + j,
                spl=1.0 if outcome == "SUCCESS" else 0.0,
                path_length=2.0,
                **{"return": 1.0 if outcome == "SUCCESS" else -1.0},
            )
            rows.append(row)
    return pd.DataFrame(rows)


def test_spl_follows_its_definition():
    got = spl(np.array([1, 1, 0, 1]), np.array([4.0, 4.0, 4.0, 0.0]), np.array([4.0, 8.0, 1.0, 0.0]))
    np.testing.assert_allclose(got, [1.0, 0.5, 0.0, 1.0])


def test_rates_per_repeat_count_outcomes():
    frame = records([["SUCCESS", "SUCCESS", "COLLISION", "TIMEOUT"], ["SUCCESS", "TIMEOUT", "TIMEOUT", "TIMEOUT"]])
    per = rates_per_repeat(frame)
    assert per["success"].tolist() == [0.5, 0.25]
    assert per["collision"].tolist() == [0.25, 0.0]
    assert per["timeout"].tolist() == [0.25, 0.75]
    assert per["episodes"].tolist() == [4, 4]
    assert per["steps"].tolist() == [11.5, 11.5]


def test_summary_mean_std_and_standard_error_across_repeats():
    frame = records([["SUCCESS"] * 3 + ["COLLISION"], ["SUCCESS"] * 2 + ["TIMEOUT"] * 2, ["SUCCESS"] + ["TIMEOUT"] * 3])
    row = summarize(rates_per_repeat(frame)).iloc[0]
    rates = np.array([0.75, 0.5, 0.25])
    assert row["repeats"] == 3 and row["episodes"] == 12
    assert row["success_mean"] == pytest.approx(rates.mean())
    assert row["success_std"] == pytest.approx(rates.std(ddof=1))
    assert row["success_se"] == pytest.approx(rates.std(ddof=1) / math.sqrt(3))
    assert row["timeout_mean"] == pytest.approx(5 / 12)


def test_one_repeat_has_no_spread_and_conditions_stay_apart():
    frame = pd.concat([records([["SUCCESS", "COLLISION"]], zone=0.0), records([["COLLISION", "COLLISION"]], zone=3.0)])
    summary = summarize(rates_per_repeat(frame))
    assert summary["eval_zone"].tolist() == [0.0, 3.0]
    assert summary["success_mean"].tolist() == [0.5, 0.0]
    assert (summary["success_std"] == 0).all() and (summary["success_se"] == 0).all()
