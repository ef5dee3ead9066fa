"""The report: every results directory under a root as one HTML page and its Markdown twin, grouped like the
paper's studies (SPEC 7): overview, success vs evaluation zone size, training curves, learning-rate study,
path plots and the configurations.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from deniednav.analysis.bars import success_bars
from deniednav.analysis.curves import lr_curves, training_curves
from deniednav.analysis.page import Page, Table
from deniednav.analysis.paths import CONDITION, path_panels
from deniednav.analysis.report_files import ReportFiles
from deniednav.analysis.report_files import figures_dir as figures_dir  # where callers have always found it
from deniednav.analysis.results import Results, load_results
from deniednav.analysis.robustness import format_robustness, relative_success_curves
from deniednav.analysis.seed_stats import add_seed_statistics
from deniednav.analysis.seeds import MEAN_SUFFIX, seed_groups, seed_labels, seed_table, with_seed_means
from deniednav.analysis.studies import DENIED_NAMES, UserStudy, effect_words, lr_studies, lr_title, study_groups
from deniednav.analysis.style import policy_colors
from deniednav.analysis.tables import lr_table, overview_table, success_table
from deniednav.evaluation.robustness import RECOVERY_M, robustness_table
from deniednav.io import parse_json
from deniednav.progress import Progress
from deniednav.validation import check_writable

EVALUATION_KEYS = ("spec", "num_envs", "wall_s", "version", "commit", "run_dir", "model")
"""What the configurations section shows of each evaluation's ``evaluation.yaml``."""
DEFAULT_WINDOW = 100
"""Episodes in the rolling mean of the training curves."""


def write_report(
    results_dir: Path,
    out: Path,
    window: int = DEFAULT_WINDOW,
    progress: bool = False,
    sources: Sequence[Path] | None = None,
    path_policies: Collection[str] | None = None,
    jobs: tuple[str, Table] | None = None,
    studies: Sequence[UserStudy] = (),
) -> tuple[Path, Path]:
    """Write the report of every results directory at or under ``results_dir``; return ``(html, markdown)``.

    ``out`` (must end in ``.html``) is one self-contained page, figures embedded as base64 PNG, each
    ``<img>`` tagged ``data-figure="<name>"``. Its twin ``out.with_suffix(".md")`` links the figure files,
    written as ``<name>.svg`` and ``<name>.png`` to :func:`figures_dir`; the figures of an earlier report that
    this one does not show are removed. The report overwrites or deletes only files it wrote, unchanged since
    (:mod:`~deniednav.analysis.report_files`): another file of those names is a
    :class:`~deniednav.analysis.report_files.ForeignFileError` naming it, before anything is written. Errors about the
    results come from :func:`~deniednav.analysis.results.load_results`. ``progress`` shows a bar over the path
    figures, the slow part (about a second each). ``sources`` limits the report to those results directories;
    ``path_policies`` limits the path plots to those policy ids (None = every policy). ``jobs``, a caption and a
    table (an experiment suite's studies and the state of their jobs), opens the report when given. ``studies``
    (a suite's, :func:`~deniednav.analysis.studies.suite_studies`) title the evaluations of their policies by
    their own titles (:func:`~deniednav.analysis.studies.study_groups`).

    Every figure colours a policy (and a seed group's mean) the same: :func:`report_colors`.
    """
    out = Path(out)
    if out.suffix != ".html":
        raise ValueError(f"the report must be an .html file, got {out}")
    check_writable(out.parent, "--out", out)
    if figures_dir(out).exists() and not figures_dir(out).is_dir():
        raise FileExistsError(
            f"{figures_dir(out)} is a file; the report at {out} keeps its figures in a folder of "
            "that name: move the file away, or choose another --out"
        )
    results = load_results(Path(results_dir), sources)
    files = ReportFiles(out)
    files.check([files.html, files.markdown])  # before the slow part; the figures once drawn, before any is moved
    created = not files.folder.exists()
    build = files.folder / f".tmp{os.getpid()}"
    try:
        page = Page(build, md_prefix=files.folder.name)
        if jobs is not None:
            page.heading(2, "Studies")
            page.text(jobs[0])
            page.table(jobs[1])
        colors = report_colors(results)
        _overview(page, results, Path(results_dir))
        _success_sections(page, results, colors, studies)
        add_seed_statistics(page, results, colors, studies=studies)
        _robustness_section(page, results, colors, studies)
        _training_section(page, results, window, colors)
        _lr_section(page, results, window, colors)
        _paths_section(page, results, progress, path_policies, colors)
        _configurations(page, results)
        title = "deniednav report"
        files.replace(page.render_html(title), page.render_markdown(title), page.written)
    finally:
        shutil.rmtree(build, ignore_errors=True)
        if created and files.folder.is_dir() and not any(files.folder.iterdir()):
            files.folder.rmdir()
    return files.html, files.markdown


def report_colors(results: Results) -> dict[str, str]:
    """The page-wide colour of every policy id and every seed group's mean (``<group> (mean of N seeds)``), from
    :func:`~deniednav.analysis.style.policy_colors`: one colour per policy in every figure."""
    ids = [str(p) for p in results.policies["policy_id"]]
    ids += [name + MEAN_SUFFIX.format(n=len(members)) for name, members in seed_groups(results.policies).items()]
    return policy_colors(ids)


def _overview(page: Page, results: Results, root: Path) -> None:
    page.heading(2, "Policies")
    page.text(
        f"{len(results.policies)} policies, {len(results.episodes)} evaluation episodes, from "
        f"{len(results.sources)} results directories under {root}."
    )
    page.table(overview_table(results.policies))


def _success_sections(
    page: Page, results: Results, colors: Mapping[str, str], studies: Sequence[UserStudy] = ()
) -> None:
    page.heading(2, "Success vs evaluation zone size")
    seeds = seed_groups(results.policies)
    for group in study_groups(results.summary, studies):
        s = group.summary
        page.heading(3, group.title)
        if group.about:
            page.text(f"Evaluations: {group.about}.")
        page.text(
            f"Mean over {_span(s['repeats'])} repeats of {_span(s['episodes'] // s['repeats'])} episodes per "
            "condition; error bars and ± are the standard error across repeats. One panel per training regime "
            "(the training zone of the sensor the evaluation denies). Each bar is labelled with its value; a "
            "thin stub at the baseline marks 0 %."
        )
        seeded = with_seed_means(s, seeds)
        labels = None
        if len(seeded) > len(s):
            labels = seed_labels(seeded, seeds)
            page.text(
                "Policies that differ only in their training seed are drawn seed by seed, then as a hatched bar "
                "'mean of N seeds': the mean over the seeds, its error bar the standard deviation across seeds "
                "(not the standard error across repeats)."
            )
        fig = success_bars(seeded, title=group.title, labels=labels, colors=colors)
        page.figure(f"success_{group.title}", fig, f"Success rate: {group.title}")
        page.table(success_table(s))
        table = seed_table(s, seeds)
        if table is not None:
            page.text(
                "Across training seeds: the success of each seed, in seed order, and their mean ± standard deviation."
            )
            page.table(table)


def _robustness_section(
    page: Page, results: Results, colors: Mapping[str, str], studies: Sequence[UserStudy] = ()
) -> None:
    """Only when some condition was evaluated both clean (eval zone 0) and under denial (eval zone > 0)."""
    frame = robustness_table(results.episodes, results.steps)
    if frame.empty:
        return
    page.heading(2, "Robustness under denial")
    page.text(
        "Each episode under denial is paired with the clean episode (eval zone 0) of the same condition, "
        "repeat and index: same spawn and goal. Relative success is the success rate under denial over the "
        "paired clean success rate; clean successes kept is the share of paired clean successes that also "
        "succeed under denial (new successes cannot make up for lost ones). Success AUC is the area under "
        "success against zone side, 0 included, over the largest side (1 = always succeeds). Crashes are "
        "split by where they ended, inside or outside a zone, and failures into crashes (risky) and timeouts "
        "(safe). These are means ± standard error across repeats."
    )
    page.text(
        "Blind distance is the mean distance an episode drives inside the denied sensor's zone [m]. After "
        f"leaving a zone, steps to recover counts the steps until the distance to the goal is {RECOVERY_M:g} m "
        "below its value at the exit, over the exits that recovered before the episode ended; exits recovered "
        "is their share. These are pooled over all episodes."
    )
    for group in study_groups(frame, studies):
        page.heading(3, f"Robustness: {group.title}")
        fig = relative_success_curves(group.summary, title=group.title, colors=colors)
        page.figure(f"robustness_{group.title}", fig, f"Relative success: {group.title}")
        page.table(format_robustness(group.summary))


def _span(values: pd.Series) -> str:
    low, high = int(values.min()), int(values.max())
    return str(low) if low == high else f"{low} to {high}"


def _training_section(page: Page, results: Results, window: int, colors: Mapping[str, str]) -> None:
    page.heading(2, "Training curves")
    panels = training_panels(results)
    if not panels:
        page.text("No training logs (training_episodes.csv) were found beside the results.")
        return
    page.text(
        f"Episode return against training steps, rolling mean over {window} episodes (band: ± one standard "
        "deviation over the same window). One panel per modality and training goal."
    )
    page.figure("training_curves", training_curves(panels, window=window, colors=colors), "Training curves")


def training_panels(results: Results) -> dict[str, dict[str, pd.DataFrame]]:
    """``{"<modality>, <goal> goal": {policy_id: log}}`` for every policy with a training log, sorted."""
    panels: dict[str, dict[str, pd.DataFrame]] = {}
    for p in results.policies.sort_values(["modality", "train_goal", "policy_id"]).itertuples(index=False):
        log = results.training_logs.get(str(p.policy_id))
        if log is not None and not log.empty:
            panels.setdefault(f"{p.modality}, {p.train_goal} goal", {})[str(p.policy_id)] = log
    return panels


def _lr_section(page: Page, results: Results, window: int, colors: Mapping[str, str]) -> None:
    """Only when some policies differ in nothing but their learning rate."""
    studies = lr_studies(results.policies)
    if not studies:
        return
    page.heading(2, "Learning-rate study")
    page.text(
        "Policies that differ only in learning rate (same algorithm, modality, training environment, other "
        "hyper-parameters, steps and preset): training curves, each in its policy's colour and labelled by its "
        "rate, and, where evaluated, success on the clean evaluation against the rate."
    )
    fig = lr_curves(studies, results.training_logs, results.summary, window=window, colors=colors)
    page.figure("learning_rate_study", fig, "Learning-rate study")
    for study in studies:
        page.heading(3, lr_title(study, studies))
        page.table(lr_table(study, results.summary))


def _paths_section(
    page: Page,
    results: Results,
    progress: bool,
    policies: Collection[str] | None,
    colors: Mapping[str, str],
) -> None:
    page.heading(2, "Paths")
    page.text(
        "Every episode of the first repeat, in the policy's colour: hollow circles mark spawns, stars goals; "
        "green dot success, red dot crash, grey cross timeout; denial zones shaded (one static zone, or every "
        "episode's random zone faintly)."
    )
    episodes = results.episodes
    if policies is not None:
        page.text(f"Drawn for {', '.join(sorted(policies))}.")
        episodes = episodes[episodes["policy_id"].isin(list(policies))]
    groups = episodes.groupby(["policy_id", *CONDITION], sort=True)
    bar = Progress(groups.ngroups, desc="report: path plots", unit="fig", enabled=progress)
    for (policy_id, *values), rows in groups:
        condition = dict(zip(CONDITION, values, strict=True))
        repeat = int(rows["repeat"].min())
        denied = DENIED_NAMES.get(str(condition["denied"]), str(condition["denied"]))
        effects = effect_words(condition)
        where = f"{condition['eval_map']} map, {condition['zone_placement']} {denied} zones"
        if effects:
            where += f" ({effects})"
        fig = path_panels(
            episodes,
            results.steps,
            str(policy_id),
            repeat=repeat,
            condition=condition,
            title=f"{policy_id}: {where}, repeat {repeat}",
            colors=colors,
        )
        name = f"paths_{policy_id}_{condition['eval_map']}_{condition['zone_placement']}_{condition['denied']}"
        page.figure(name, fig, f"Paths of {policy_id}, {where}")
        bar.advance()
    bar.close()


def _configurations(page: Page, results: Results) -> None:
    page.heading(2, "Configurations")
    for p in results.policies.itertuples(index=False):
        evaluations = results.evaluations.get(str(p.policy_id), ())
        config = next((e["train_config"] for e in evaluations if e.get("train_config")), None)
        if config is None:
            config = parse_json(str(p.train_config))
        blocks = [("training config", _yaml(config) if config else "unknown\n")]
        for i, evaluation in enumerate(evaluations):
            spec = {
                k: evaluation.get(k) for k in ("spec", "num_envs", "wall_s", "version", "commit", "run_dir", "model")
            }
            blocks.append((f"evaluation {i + 1} of {len(evaluations)}", _yaml(spec)))
        page.details(str(p.policy_id), blocks)


def _yaml(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
