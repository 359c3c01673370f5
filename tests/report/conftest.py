"""Session fixture of the report tests: one real short `insmc run --report` into a tmp dir.

The binary is $INSMC_BIN, else <repo>/build/insmc (scripts/test builds it before running pytest).
The scenario is tests/report/short_drive.yaml: 20 trials, 30 s alignment + 150 s drive, one
30 s outage; the run takes a few seconds.
"""

import os
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCENARIO = os.path.join(ROOT, "tests", "report", "short_drive.yaml")
REPORT_PY = os.path.join(ROOT, "analysis", "report", "report.py")


def insmc_binary():
    return os.environ.get("INSMC_BIN", os.path.join(ROOT, "build", "insmc"))


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    binary = insmc_binary()
    if not os.path.isfile(binary):
        pytest.fail(f"{binary} not found: build it first (scripts/test does), or set INSMC_BIN")
    out = tmp_path_factory.mktemp("short_drive")
    env = dict(os.environ, INSMC_SOURCE_DIR=ROOT)
    proc = subprocess.run([binary, "run", SCENARIO, "--out", str(out), "--threads", "2", "--report"],
                          cwd=str(out), env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"insmc run --report failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return out
