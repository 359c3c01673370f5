"""The HTML report of a real short run (conftest.py): every figure and table is there, the page
is self-contained and references no missing file, and every number in its tables is the one in
summary.json (each cell names its summary.json key; report.py documents the attributes)."""

import base64
import json
import math
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser

import pytest

from conftest import REPORT_PY, ROOT, SCENARIO, insmc_binary

sys.path.insert(0, os.path.join(ROOT, "analysis", "report"))
import report  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class Page(HTMLParser):
    """Collects images, links, figures, tables and the tied table cells of report.html."""

    def __init__(self):
        super().__init__()
        self.images, self.links, self.figures, self.tables, self.cells = [], [], [], [], []
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if key in a and not a[key].startswith("#"):
                (self.images if tag == "img" else self.links).append(a[key])
        if tag == "figure":
            self.figures.append(a.get("id"))
        if tag == "table":
            self.tables.append(a.get("id"))
        if tag == "td" and "data-key" in a:
            self._cell = {"key": a["data-key"], "value": a["data-value"], "text": ""}

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self.cells.append(self._cell)
            self._cell = None


@pytest.fixture(scope="session")
def page(run_dir):
    with open(run_dir / "report.html", encoding="utf-8") as f:
        text = f.read()
    p = Page()
    p.feed(text)
    return p


@pytest.fixture(scope="session")
def summary(run_dir):
    with open(run_dir / "summary.json") as f:
        return json.load(f)


def test_given_a_run_with_report_then_the_report_and_its_pngs_are_written_atomically(run_dir):
    assert (run_dir / "report.html").is_file()
    assert list(run_dir.glob("*.png")), "no PNG beside the report"
    assert not [p.name for p in run_dir.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_given_the_scenario_then_every_figure_of_the_issue_is_in_the_report(page, summary):
    names = [e["name"] for e in summary["estimators"]]
    expected = ["fig1_trajectory_integrated", "fig1_trajectory_ins_only", "fig1_position_time", "fig4_outage_drift"]
    expected += [f"fig2_errors_{n}" for n in names] + [f"fig3_consistency_{n}" for n in names]
    expected += [f"fig5_sensor_errors_{n}" for n in names if n.startswith("ekf15")]
    missing = [f for f in expected if f not in page.figures]
    assert not missing, f"figures missing: {missing}"
    assert len(page.images) == len(page.figures)


def test_given_the_report_then_it_is_self_contained_and_references_no_missing_file(run_dir, page):
    for src in page.images:
        assert src.startswith("data:image/png;base64,"), f"image not embedded: {src[:60]}"
        assert base64.b64decode(src.split(",", 1)[1])[:8] == PNG_MAGIC
    for href in page.links:
        assert "://" not in href, f"external reference {href}"
        assert (run_dir / href).is_file(), f"report links to missing {href}"


def test_given_the_report_then_every_table_is_there(page, summary):
    for t in ("table-estimators", "table-blocks", "table-windows", "table-outages", "table-run"):
        assert t in page.tables
    # No Table 1 for a scenario other than paper_drive (summary.json has none either).
    assert ("table1" in page.tables) == ("table1" in summary)
    keys = {c["key"] for c in page.cells}
    for i, e in enumerate(summary["estimators"]):
        assert f"estimators[{i}].epochs.anees_inside.state.all.fraction" in keys
        assert f"estimators[{i}].epochs.anis_inside.all.fraction" in keys
        assert f"estimators[{i}].epochs.mean_rms_over_epochs.pos_horizontal_m" in keys
        # every block the estimator has, in every consistency window
        for w, win in enumerate(e["trial_mean_consistency"]):
            assert f"estimators[{i}].trial_mean_consistency[{w}].groups.state.mean" in keys
        for g in e["trial_mean_consistency"][0]["groups"]:
            assert f"estimators[{i}].trial_mean_consistency[0].groups.{g}.mean" in keys
        for w in range(len(e["outages"]["windows"])):
            for c, cp in enumerate(e["outages"]["windows"][w]["checkpoints"]):
                for stat in ("p50_m", "p95_m", "max_m"):
                    assert f"estimators[{i}].outages.windows[{w}].checkpoints[{c}].horizontal.{stat}" in keys, cp
    for k in ("scenario.content_hash", "seed", "trials", "git_commit", "run.wall_s", "run.imu_epochs_per_s_per_core"):
        assert k in keys


def _shown_number(text):
    m = re.search(r"-?\d+(\.\d+)?(e[-+]?\d+)?", text)
    return (float(m.group(0)), len(m.group(1)) - 1 if m.group(1) else 0) if m else (None, 0)


def test_given_the_tables_then_every_number_equals_the_one_in_summary_json(page, summary):
    assert len(page.cells) > 50
    for c in page.cells:
        value = report.lookup(summary, c["key"])
        if value is None:
            assert c["value"] == "" and c["text"] == "n/a", c
            continue
        if isinstance(value, str):
            assert c["text"] == value, c
            continue
        # The exact value is carried along, and the text is it rounded to the digits shown.
        assert float(c["value"]) == float(value), c
        shown, decimals = _shown_number(c["text"])
        scale = 100.0 if c["text"].endswith("%") else 1.0
        if "e" in c["text"]:
            assert math.isclose(shown, value * scale, rel_tol=10 ** -(decimals)), c
        else:
            assert abs(shown - value * scale) <= 0.5 * 10 ** -decimals + 1e-9 * abs(value * scale), c


def test_given_the_estimator_table_then_plain_words_say_whether_each_filter_is_consistent(run_dir, summary):
    text = (run_dir / "report.html").read_text(encoding="utf-8")
    # Each row's reading states the ANEES fraction of summary.json and the word the report's
    # documented rule gives for it (>= 90 % consistent, >= 50 % marginal, else inconsistent).
    for e in summary["estimators"]:
        f = e["epochs"]["anees_inside"]["state"]["all"]["fraction"]
        row = re.search(r"<tr><td>" + re.escape(e["name"]) + r"</td>(.*?)</tr>", text, re.S)
        assert row, e["name"]
        if f is None:
            assert "no statistic" in row.group(1)
            continue
        word = ("consistent" if f >= report.CONSISTENT_FRACTION
                else "marginal" if f >= report.MARGINAL_FRACTION else "inconsistent")
        assert f"{100 * f:.1f} % of epochs inside the 95 % band: {word}" in row.group(1), (e["name"], f)
    # The fixture has both kinds: the full filter on the errors it models, the paper's 9-state
    # filter ignoring the sensor biases.
    assert "band: consistent" in text and "band: inconsistent" in text


def test_given_a_results_dir_without_summary_then_the_report_fails_naming_the_file(run_dir, tmp_path):
    for name in ("epochs.csv", "trajectory.csv", "gps_fixes.csv", "outage_curves.csv"):
        shutil.copy(run_dir / name, tmp_path / name)
    proc = subprocess.run(["/usr/bin/python3", REPORT_PY, str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "summary.json" in proc.stderr
    assert not (tmp_path / "report.html").exists()


def test_given_a_failing_report_then_insmc_run_exits_1_and_keeps_the_results(tmp_path):
    # A source dir without analysis/report/report.py: python exits 2, insmc must say so.
    env = dict(os.environ, INSMC_SOURCE_DIR=str(tmp_path / "nowhere"))
    out = tmp_path / "out"
    proc = subprocess.run([insmc_binary(), "run", SCENARIO, "--out", str(out), "--trials", "2", "--report"],
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 1
    assert "report" in proc.stderr and "complete" in proc.stderr
    assert (out / "summary.json").is_file()
    assert not (out / "report.html").exists()
