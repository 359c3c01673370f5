"""Reading one `insmc run` result directory (results/README.md documents every file and column).

Only the files the run wrote are read: summary.json, epochs.csv, outage_curves.csv,
trajectory.csv, gps_fixes.csv (trials.csv is not needed by the report). Units are those of the
files: SI, with the unit in each column name; positions east/north/up metres from the truth's first
sample; errors estimate minus truth.

Before anything is read the directory must hold one complete run: summary.json there, and every
file its manifest (run.files) lists matching in size and FNV-1a 64 (result_files.py). Anything
missing, truncated, another run's or empty (no statistics epoch at all: the filters never started)
is a ResultsError naming the directory and what is wrong.
"""

import csv
import math
import os

import numpy as np

import result_files

REQUIRED = ("summary.json", "epochs.csv", "outage_curves.csv", "trajectory.csv", "gps_fixes.csv")


class ResultsError(RuntimeError):
    """A result file is missing or malformed; the message names the file (and line/column)."""


def _number(text):
    try:
        return float(text)
    except ValueError:
        return None


class Table:
    """A CSV as columns: numeric columns become float arrays ('nan' stays NaN, '' is NaN), the
    others stay string arrays. rows(**eq) selects rows by string equality of columns."""

    def __init__(self, path):
        self.path = path
        try:
            with open(path, newline="") as f:
                reader = csv.reader(f)
                header = next(reader, None)
                if not header:
                    raise ResultsError(f"{path}:1: empty file, expected a header line")
                raw = [[] for _ in header]
                for line_no, row in enumerate(reader, start=2):
                    if len(row) != len(header):
                        raise ResultsError(f"{path}:{line_no}: {len(row)} fields, the header has {len(header)}")
                    for i, v in enumerate(row):
                        raw[i].append(v)
        except OSError as e:
            raise ResultsError(f"{path}: cannot read: {e.strerror}") from e
        self.columns = {}
        for name, values in zip(header, raw):
            nums = [_number(v) if v != "" else math.nan for v in values]
            if all(n is not None for n in nums):
                self.columns[name] = np.array(nums, dtype=float)
            else:
                self.columns[name] = np.array(values, dtype=object)
        self.header = header
        self.n = len(raw[0]) if raw else 0

    def __getitem__(self, name):
        if name not in self.columns:
            raise ResultsError(f"{self.path}: no column '{name}'")
        return self.columns[name]

    def __contains__(self, name):
        return name in self.columns

    def select(self, mask):
        out = Table.__new__(Table)
        out.path, out.header = self.path, self.header
        out.columns = {k: v[mask] for k, v in self.columns.items()}
        out.n = int(np.count_nonzero(mask))
        return out

    def where(self, column, value):
        return self.select(self[column].astype(str) == str(value))


class Results:
    """Everything the report shows, loaded once."""

    def __init__(self, out_dir):
        self.dir = os.path.abspath(out_dir)
        self.report_files = None  # result_files.ReportFiles of the report being built, if any
        try:
            self.summary = result_files.load_marker(self.dir, "summary.json", "an `insmc run`")
            self.run_id = result_files.check_manifest(self.dir, self.summary, "summary.json")
        except result_files.DirectoryError as e:
            raise ResultsError(str(e)) from e
        path = os.path.join(self.dir, "summary.json")
        listed = result_files.listed(self.summary)
        for name in REQUIRED[1:]:
            if not os.path.isfile(os.path.join(self.dir, name)):
                raise ResultsError(f"{self.dir}: {name} is missing beside summary.json: the run's files are incomplete")
            if listed is not None and name not in listed:
                raise ResultsError(f"{self.dir}: {name} is not in summary.json's manifest: it is not this run's file")
        for key, kind in (("scenario", dict), ("estimators", list), ("trials", int), ("seed", int), ("run", dict)):
            if not isinstance(self.summary.get(key), kind):
                raise ResultsError(f"{path}: key '{key}' missing or not a{'n' if kind is int else ''} {kind.__name__}")
        if not self.summary["estimators"] or not all(isinstance(e, dict) and "name" in e for e in self.summary["estimators"]):
            raise ResultsError(f"{path}: 'estimators' names no estimator: nothing to report")
        self.warnings = self.summary.get("warnings") or []
        if not isinstance(self.warnings, list) or not all(isinstance(w, dict) for w in self.warnings):
            raise ResultsError(f"{path}: key 'warnings' must be a list of objects (code, message, estimator, count)")
        self.epochs = Table(os.path.join(self.dir, "epochs.csv"))
        self.curves = Table(os.path.join(self.dir, "outage_curves.csv"))
        self.trajectory = Table(os.path.join(self.dir, "trajectory.csv"))
        self.fixes = Table(os.path.join(self.dir, "gps_fixes.csv"))
        for table, what in ((self.epochs, "no estimator produced a statistics epoch (did the filters ever start?)"),
                            (self.trajectory, f"trial {self.summary.get('trajectory_trial', 0)} has no output epoch")):
            if table.n == 0:
                raise ResultsError(f"{self.dir}: {os.path.basename(table.path)} has no rows, only its header: {what}; "
                                   "nothing to report")
        names = [e["name"] for e in self.summary["estimators"]]
        # The figures show the estimators with rows in both tables; one without (it never started)
        # is named on the page instead of drawn empty.
        present = set(self.epochs["estimator"].astype(str)) & set(self.trajectory["estimator"].astype(str))
        self.estimators = [n for n in names if n in present]
        self.without_rows = [n for n in names if n not in present]
        if not self.estimators:
            raise ResultsError(f"{self.dir}: no estimator of summary.json ({', '.join(names)}) has rows in both epochs.csv "
                               "and trajectory.csv; nothing to report")
        self.by_name = {e["name"]: e for e in self.summary["estimators"]}
        # Outage windows (the scenario's, identical for every estimator).
        first = self.summary["estimators"][0] if self.summary["estimators"] else {}
        self.outages = [(w["start_s"], w["duration_s"]) for w in first.get("outages", {}).get("windows", [])]

    @property
    def name(self):
        return self.summary["scenario"]["name"]

    def integrated(self):
        """The integrated filters, best first (the largest layout that ran is the headline one)."""
        order = ["ekf33", "ekf27_gs", "ekf24", "ekf18_gps", "ekf21_sf", "ekf15_full", "ekf15_paper", "ekf9_full", "ekf9_paper"]
        return [n for n in order if n in self.estimators]

    def sensor_estimators(self):
        """Filters that estimate the six sensor-error states (ins_only carries them in P only)."""
        return [n for n in self.estimators if n.startswith("ekf") and not n.startswith("ekf9")]

    def layout_blocks(self, name):
        """The optional state blocks (nav/error_state.hpp) the estimator carries, by its trajectory
        columns that hold a value: a subset of "gps", "scale", "gsens"."""
        e = self.trajectory.where("estimator", name)
        if len(e["t_s"]) == 0:
            return []
        have = lambda col: col in e and np.isfinite(e[col]).any()
        out = []
        if have("gps_sigma_e_m"):
            out.append("gps")
        if have("gyro_sf_sigma_x_ppm"):
            out.append("scale")
        if have("gyro_gs_sigma_xx_dphpg"):
            out.append("gsens")
        return out
