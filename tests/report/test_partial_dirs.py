"""The report scripts on directories that do not hold one complete run (empty, no summary.json,
another run's or a truncated file, no epochs at all, malformed JSON): one message naming the
directory and what is wrong, exit 2, never a traceback. Also: summary.json's warnings at the top
of report.html, report_files.json, the FNV-1a 64 of result_files.py against insmc's, and the
directory rules seen from the command line (a second run refused, a stale report removed)."""

import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from conftest import REPORT_PY, ROOT, SCENARIO, insmc_binary

sys.path.insert(0, os.path.join(ROOT, "analysis", "report"))
import result_files  # noqa: E402

SWEEP_REPORT_PY = os.path.join(ROOT, "analysis", "report", "sweep_report.py")
ALLAN_PLOT_PY = os.path.join(ROOT, "analysis", "report", "allan_plot.py")
PYTHON = "/usr/bin/python3"


def run_script(*args):
    return subprocess.run([PYTHON, *map(str, args)], capture_output=True, text=True, timeout=300)


def expect_refusal(proc, *words):
    """Exit 2 with one line on stderr holding every word, and no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


def copy_run(run_dir, dest):
    """The run's own files (summary.json and what its manifest lists), without the report."""
    os.makedirs(dest)
    with open(run_dir / "summary.json") as f:
        summary = json.load(f)
    for name in ["summary.json"] + [e["name"] for e in summary["run"]["files"]]:
        shutil.copy(run_dir / name, dest / name)
    return dest


def load(path):
    with open(path) as f:
        return json.load(f)


def save(path, data):
    with open(path, "w") as f:
        json.dump(data, f, indent=2)


def remanifest(directory):
    """Make summary.json's manifest describe the files as they now are (a test-made run)."""
    s = load(directory / "summary.json")
    for e in s["run"]["files"]:
        p = directory / e["name"]
        e["bytes"], e["fnv1a64"] = os.path.getsize(p), result_files.file_fnv1a64_hex(p)
    save(directory / "summary.json", s)


# ---- FNV-1a 64 as insmc computes it ----

def test_given_the_published_vectors_and_random_bytes_then_the_vectorised_fnv1a64_is_the_bytewise_one():
    for data, want in ((b"", 0xcbf29ce484222325), (b"a", 0xaf63dc4c8601ec8c), (b"foobar", 0x85944171f73967e8)):
        assert result_files.fnv1a64(data) == want

    def bytewise(data, h=result_files.FNV_OFFSET):
        for b in data:
            h = ((h ^ b) * result_files.FNV_PRIME) & ((1 << 64) - 1)
        return h

    rng = __import__("random").Random(3)
    for n in (1, 63, 64, 65, 1000, 70000):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert result_files.fnv1a64(data) == bytewise(data), n
        assert result_files.fnv1a64(data[n // 3:], result_files.fnv1a64(data[:n // 3])) == bytewise(data), n


def test_given_a_real_run_then_its_manifest_matches_every_file_by_size_and_python_fnv(run_dir):
    s = load(run_dir / "summary.json")
    names = [e["name"] for e in s["run"]["files"]]
    assert names == ["trials.csv", "epochs.csv", "outage_curves.csv", "trajectory.csv", "gps_fixes.csv"]
    assert result_files.check_manifest(str(run_dir), s, "summary.json") == s["run"]["run_id"]
    for e in s["run"]["files"]:
        assert e["bytes"] == os.path.getsize(run_dir / e["name"])
        assert e["fnv1a64"] == result_files.file_fnv1a64_hex(run_dir / e["name"])


def test_given_a_report_then_report_files_json_lists_exactly_its_files(run_dir):
    listed = load(run_dir / "report_files.json")
    pngs = sorted(p.name for p in run_dir.glob("*.png"))
    assert sorted(listed["files"]) == sorted(["report.html"] + pngs)
    assert listed["run_id"] == load(run_dir / "summary.json")["run"]["run_id"]


# ---- Directories without one complete run ----

def test_given_an_empty_directory_then_the_report_says_so_and_exits_2(tmp_path):
    expect_refusal(run_script(REPORT_PY, tmp_path), tmp_path, "empty", "summary.json")
    assert os.listdir(tmp_path) == []


def test_given_no_directory_then_the_report_says_so_and_exits_2(tmp_path):
    expect_refusal(run_script(REPORT_PY, tmp_path / "nowhere"), tmp_path / "nowhere", "no such directory")


def test_given_data_files_without_summary_json_then_the_directory_holds_no_complete_run(run_dir, tmp_path):
    d = copy_run(run_dir, tmp_path / "d")
    os.remove(d / "summary.json")
    expect_refusal(run_script(REPORT_PY, d), d, "no summary.json", "no complete run")
    # And with the lock file a run left when it died
    (d / ".insmc.lock").write_text("pid 999999999\nstarted 2020-01-01T00:00:00Z\ncommand insmc run x.yaml\n")
    expect_refusal(run_script(REPORT_PY, d), d, "died before finishing", "pid 999999999")
    assert not (d / "report.html").exists()


def test_given_another_runs_epochs_csv_then_the_manifest_does_not_match_and_the_report_refuses(run_dir, tmp_path):
    other = tmp_path / "other"
    proc = subprocess.run([insmc_binary(), "run", SCENARIO, "--out", str(other), "--trials", "3", "--seed", "99"],
                          capture_output=True, text=True, timeout=600, env=dict(os.environ, INSMC_SOURCE_DIR=ROOT))
    assert proc.returncode == 0, proc.stderr
    d = copy_run(run_dir, tmp_path / "d")
    shutil.copy(other / "epochs.csv", d / "epochs.csv")
    expect_refusal(run_script(REPORT_PY, d), d, "epochs.csv", "summary.json says", "one consistent run")
    assert not (d / "report.html").exists()


def test_given_a_truncated_or_altered_file_then_the_report_names_it(run_dir, tmp_path):
    d = copy_run(run_dir, tmp_path / "d")
    text = (d / "trajectory.csv").read_bytes()
    (d / "trajectory.csv").write_bytes(text[: len(text) // 2])
    expect_refusal(run_script(REPORT_PY, d), d, "trajectory.csv", "bytes", "truncated")
    # The same size, one digit changed: only the hash can tell
    altered = bytearray(text)
    altered[-3] = ord("1") if altered[-3] != ord("1") else ord("2")
    (d / "trajectory.csv").write_bytes(bytes(altered))
    expect_refusal(run_script(REPORT_PY, d), d, "trajectory.csv", "FNV-1a 64")


def test_given_a_run_whose_filters_never_started_then_the_report_says_there_is_nothing_to_report(run_dir, tmp_path):
    # epochs.csv with only its header, trials.csv of NaN, summary.json with no epochs: and a
    # manifest that matches, so only the emptiness is wrong.
    d = copy_run(run_dir, tmp_path / "d")
    header = (d / "epochs.csv").read_text().splitlines()[0]
    (d / "epochs.csv").write_text(header + "\n")
    rows = (d / "trials.csv").read_text().splitlines()
    nan_rows = [",".join(r.split(",")[:2] + ["nan"] * (len(r.split(",")) - 2)) for r in rows[1:]]
    (d / "trials.csv").write_text("\n".join([rows[0]] + nan_rows) + "\n")
    s = load(d / "summary.json")
    for e in s["estimators"]:
        e["epochs"]["epochs"] = 0
    save(d / "summary.json", s)
    remanifest(d)
    expect_refusal(run_script(REPORT_PY, d), d, "epochs.csv", "no rows", "nothing to report")
    assert not (d / "report.html").exists()


def test_given_a_malformed_summary_json_then_the_report_names_its_line(run_dir, tmp_path):
    d = copy_run(run_dir, tmp_path / "d")
    text = (d / "summary.json").read_text()
    (d / "summary.json").write_text(text[: len(text) // 2])
    expect_refusal(run_script(REPORT_PY, d), "summary.json:", "not valid JSON")
    (d / "summary.json").write_text('{"run": {}}')
    expect_refusal(run_script(REPORT_PY, d), "summary.json", "key 'scenario'")
    s = json.loads(text)
    s["warnings"] = "none"
    save(d / "summary.json", s)
    expect_refusal(run_script(REPORT_PY, d), "summary.json", "'warnings' must be a list")


def test_given_a_sweep_directory_that_is_empty_malformed_or_without_rows_then_sweep_report_refuses(tmp_path):
    expect_refusal(run_script(SWEEP_REPORT_PY, tmp_path), tmp_path, "no sweep.json")
    (tmp_path / "sweep.json").write_text('{"sweep": {"name": "x"')
    expect_refusal(run_script(SWEEP_REPORT_PY, tmp_path), "sweep.json:", "not valid JSON")
    save(tmp_path / "sweep.json", {"sweep": {"name": "x", "base": "b", "kind": "grid"}, "parameters": [], "rows": [],
                                   "estimator": "ekf15_full", "trials": 1, "seed": 1, "git_commit": "unknown",
                                   "consistency_rule": {}, "recommended": None})
    expect_refusal(run_script(SWEEP_REPORT_PY, tmp_path), "sweep.json", "no rows")
    assert not (tmp_path / "report.html").exists()


def test_given_missing_or_empty_allan_files_then_allan_plot_refuses(tmp_path):
    expect_refusal(run_script(ALLAN_PLOT_PY, "--csv", tmp_path / "allan.csv", "--json", tmp_path / "allan.json",
                              "--out", tmp_path / "allan.png"), "allan.csv", "cannot read")
    (tmp_path / "allan.csv").write_text("tau_s,gyro_x_adev_rad_s\n")
    expect_refusal(run_script(ALLAN_PLOT_PY, "--csv", tmp_path / "allan.csv", "--json", tmp_path / "allan.json",
                              "--out", tmp_path / "allan.png"), "allan.csv", "no rows")
    assert not (tmp_path / "allan.png").exists()


# ---- Warnings ----

def test_given_no_warnings_then_the_report_has_no_warnings_box_and_does_not_say_none(run_dir):
    text = (run_dir / "report.html").read_text(encoding="utf-8")
    assert 'class="warnings"' not in text
    assert "no warning" not in text.lower()


def test_given_two_warnings_in_summary_json_then_they_are_in_a_box_at_the_top_of_the_report(run_dir, tmp_path):
    d = copy_run(run_dir, tmp_path / "d")
    s = load(d / "summary.json")
    s["warnings"] = [
        {"code": "nees_failed", "message": "The NEES could not be solved at 3 epochs.", "estimator": "ekf15_full",
         "count": 3},
        {"code": "gps_resets", "message": "The filter reset to a GPS fix after gating every fix out.",
         "estimator": None, "count": 12},
    ]
    save(d / "summary.json", s)  # the marker is not in its own manifest: the run stays consistent
    proc = run_script(REPORT_PY, d)
    assert proc.returncode == 0, proc.stderr
    text = (d / "report.html").read_text(encoding="utf-8")
    box = text.find('<div class="warnings"')
    assert box >= 0, "no warnings box"
    end = text.find("</div>", box)
    inside = text[box:end]
    for w in s["warnings"]:
        assert w["code"] in inside and w["message"] in inside
    assert "estimator ekf15_full" in inside and "count 3" in inside and "count 12" in inside
    assert "2 warnings" in inside
    # At the top: right after the title, before the description, every table and every figure
    assert box < text.find('<p class="note">') and box < text.find("<table") and box < text.find("<figure")
    assert text.find("<h1>") < box


# ---- The result directory from the command line ----

def test_given_a_report_of_a_previous_run_when_run_again_without_report_then_it_is_gone_and_notes_stay(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, INSMC_SOURCE_DIR=ROOT)
    cmd = [insmc_binary(), "run", SCENARIO, "--out", str(out), "--trials", "3"]
    assert subprocess.run(cmd + ["--report"], env=env, capture_output=True, timeout=600).returncode == 0
    assert (out / "report.html").is_file() and list(out.glob("*.png"))
    (out / "notes.txt").write_text("mine\n")
    proc = subprocess.run(cmd + ["--seed", "4"], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert not (out / "report.html").exists() and not list(out.glob("*.png"))
    assert not (out / "report_files.json").exists()
    assert (out / "notes.txt").read_text() == "mine\n"
    s = load(out / "summary.json")
    assert s["seed"] == 4
    result_files.check_manifest(str(out), s, "summary.json")
    assert sorted(os.listdir(out)) == sorted(["summary.json", "notes.txt"] + [e["name"] for e in s["run"]["files"]])


def test_given_a_live_run_when_a_second_insmc_run_starts_into_its_directory_then_it_is_refused(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, INSMC_SOURCE_DIR=ROOT)
    first = subprocess.Popen([insmc_binary(), "run", SCENARIO, "--out", str(out), "--trials", "200", "--seed", "1"],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        lock = out / ".insmc.lock"
        for _ in range(200):
            if lock.exists() and "pid " in lock.read_text():
                break
            time.sleep(0.05)
        second = subprocess.run([insmc_binary(), "run", SCENARIO, "--out", str(out), "--trials", "3", "--seed", "2"],
                                env=env, capture_output=True, text=True, timeout=600)
        assert first.poll() is None, "the first run ended before the second started: the test proves nothing"
        assert second.returncode == 1, second.stderr
        assert str(out) in second.stderr and f"pid {first.pid}" in second.stderr, second.stderr
        assert "another insmc run" in second.stderr
        assert first.wait(timeout=600) == 0
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    s = load(out / "summary.json")
    assert s["seed"] == 1 and s["trials"] == 200
    result_files.check_manifest(str(out), s, "summary.json")
