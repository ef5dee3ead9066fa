"""The report: a self-contained HTML page and a Markdown twin that show every figure written, and only those."""

import re
from dataclasses import replace

import pytest

from deniednav.analysis.report import figures_dir, write_report

from .fake_records import LIDAR_STUDY, FakePolicy, write_study


@pytest.fixture(scope="module")
def full_report(full_root, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "report.html"
    return write_report(full_root, out)


def figure_files(html_path):
    return sorted(p for p in figures_dir(html_path).iterdir() if p.suffix in (".svg", ".png"))


def test_both_pages_exist_and_every_figure_is_svg_and_png(full_report):
    html_path, md_path = full_report
    assert html_path.is_file() and md_path == html_path.with_suffix(".md") and md_path.is_file()
    files = figure_files(html_path)
    stems = {p.name.rsplit(".", 1)[0] for p in files}
    assert {p.name for p in files} == {f"{s}.{ext}" for s in stems for ext in ("svg", "png")}
    assert {"training_curves", "learning_rate_study", "success_Lidar_noise_study"} <= stems
    assert sum(s.startswith("paths_") for s in stems) == 6  # one per policy and evaluation condition


def test_markdown_links_every_figure_file_and_html_shows_every_figure(full_report):
    html_path, md_path = full_report
    md, html = md_path.read_text(), html_path.read_text()
    files = figure_files(html_path)
    for f in files:
        assert f"{html_path.stem}_figures/{f.name}" in md
    shown = set(re.findall(r'data-figure="([^"]+)"', html))
    assert shown == {f.name.rsplit(".", 1)[0] for f in files}
    linked = set(re.findall(r"\]\(([^)]+)\)", md))
    assert linked == {f"{html_path.stem}_figures/{f.name}" for f in files}


def test_html_is_self_contained(full_report):
    html = full_report[0].read_text()
    sources = re.findall(r'src="([^"]*)"', html)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "<link" not in html and "<script" not in html


def test_sections_follow_the_studies(full_report):
    html, md = full_report[0].read_text(), full_report[1].read_text()
    for heading in (
        "Policies",
        "Success vs evaluation zone size",
        "Lidar noise study",
        "Camera denial study — empty map, static zone",
        "Training curves",
        "Learning-rate study",
        "Paths",
        "Configurations",
    ):
        assert heading in md and heading in html
    assert html.count("<details>") == 6
    assert "learning_rate: 0.03" in md  # the training config as YAML
    assert re.search(r"\| \d+\.\d ± \d+\.\d \|", md)  # rates as mean ± SE in the tables


def test_no_learning_rate_section_without_a_learning_rate_study(lidar_root, tmp_path):
    html_path, md_path = write_report(lidar_root, tmp_path / "r.html")
    assert "Learning-rate study" not in md_path.read_text()
    assert "Learning-rate study" not in html_path.read_text()
    assert not (figures_dir(html_path) / "learning_rate_study.png").exists()


def test_text_is_escaped(tmp_path):
    odd = replace(LIDAR_STUDY[0], policy_id="ppo<b>&co", zones=(0.0,), repeats=1)
    html_path, _ = write_report(write_study(tmp_path / "res", (odd,)), tmp_path / "r.html")
    html = html_path.read_text()
    assert "ppo&lt;b&gt;&amp;co" in html and "ppo<b>" not in html


def test_a_rerun_removes_its_own_stale_figures_and_keeps_foreign_ones(lidar_root, tmp_path):
    out = tmp_path / "r.html"
    write_report(lidar_root, out)
    own = [p for p in figure_files(out) if p.name.startswith("paths_")]
    assert own
    foreign = [figures_dir(out) / "old_figure.png", figures_dir(out) / "mine.svg"]
    for path in foreign:
        path.write_bytes(b"not the report's")
    write_report(lidar_root, out, path_policies=())  # no path plots this time
    assert not any(p.exists() for p in own)
    assert all(p.read_bytes() == b"not the report's" for p in foreign)
    assert not [p for p in figures_dir(out).iterdir() if p.name.startswith(".tmp")]


def test_refuses_to_overwrite_what_it_did_not_write(lidar_root, tmp_path):
    out = tmp_path / "r.html"
    md = out.with_suffix(".md")
    md.write_text("my notes")
    with pytest.raises(FileExistsError, match=r"r\.md was not written by deniednav report"):
        write_report(lidar_root, out)
    assert md.read_text() == "my notes" and not out.exists() and not figures_dir(out).exists()
    md.unlink()
    write_report(lidar_root, out)  # then a rerun may replace its own files
    write_report(lidar_root, out)
    md.write_text(md.read_text() + "\nmy edit")
    with pytest.raises(FileExistsError, match=r"r\.md was edited since"):
        write_report(lidar_root, out)
    assert md.read_text().endswith("my edit")


def test_refuses_to_overwrite_a_foreign_figure_of_the_same_name(lidar_root, tmp_path):
    out = tmp_path / "r.html"
    figure = figures_dir(out) / "training_curves.png"
    figure.parent.mkdir()
    figure.write_bytes(b"mine")
    with pytest.raises(FileExistsError, match=r"training_curves\.png was not written"):
        write_report(lidar_root, out)
    assert figure.read_bytes() == b"mine" and not out.exists() and not out.with_suffix(".md").exists()
    assert sorted(p.name for p in figure.parent.iterdir()) == ["training_curves.png"]


def test_cli_refuses_a_foreign_html(lidar_root, tmp_path, capsys):
    from deniednav.cli import main

    out = tmp_path / "x.html"
    out.write_text("<p>mine</p>")
    assert main(["report", str(lidar_root), "--out", str(out)]) == 2
    assert f"{out} was not written by deniednav report" in capsys.readouterr().err
    assert out.read_text() == "<p>mine</p>"


def test_errors(tmp_path, lidar_root):
    with pytest.raises(ValueError, match=r"report\.md"):
        write_report(lidar_root, tmp_path / "report.md")
    with pytest.raises(FileNotFoundError, match="missing"):
        write_report(tmp_path / "missing", tmp_path / "r.html")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=r"episodes\.parquet"):
        write_report(tmp_path / "empty", tmp_path / "r.html")


def test_cli_writes_the_report_and_names_bad_input(lidar_root, tmp_path, capsys):
    from deniednav.cli import main

    out = tmp_path / "r" / "report.html"
    assert main(["report", str(lidar_root), "--out", str(out)]) == 0
    assert out.is_file() and out.with_suffix(".md").is_file() and "wrote" in capsys.readouterr().out
    assert main(["report", str(tmp_path / "nothing"), "--out", str(tmp_path / "x.html")]) == 2
    assert "nothing" in capsys.readouterr().err
    assert main(["report", str(lidar_root), "--out", str(tmp_path / "x.pdf")]) == 2
    assert ".html" in capsys.readouterr().err


def test_new_denials_get_their_own_sections_and_labels(tmp_path):
    dropout = "dropout(probability=0.5)"
    write_study(
        tmp_path,
        (
            FakePolicy(
                "ppo-dropout",
                lidar_effect=dropout,
                train_lidar_zone=7.0,
                train_env={"lidar_effect": dropout},
                curriculum_steps=500,
            ),
            FakePolicy("ppo-gnss", denied="goal", train_goal_zone=3.0),
        ),
    )
    md = write_report(tmp_path, tmp_path / "r.html")[1].read_text()
    for text in (
        "### Lidar denial study: dropout(probability=0.5)",
        "### GNSS denial study: goal_noise",
        "### Robustness: GNSS denial study: goal_noise",
        "trained on 7x7 m dropout(probability=0.5) zones, grown over the first 50 % of steps",
        "trained on 3x3 m goal_noise zones",
        r"Paths of ppo-gnss, td3 map, random GNSS zones (goal\_noise)",
        "Paths of ppo-dropout, td3 map, random Lidar zones (dropout(probability=0.5))",
    ):
        assert text in md, text
