#!/usr/bin/python3
"""allan.png for `insmc allan`: the overlapping Allan deviation of each IMU axis, log-log.

Reads allan.csv (tau_s and, per axis, adev / adev_lo / adev_hi in SI: rad/s, m/s^2) and allan.json
(the fits, study/allan.hpp) and draws two panels, gyro in deg/h and accel in mg, each axis with
its confidence band and the fitted IEEE Std 952 lines: slope -1/2 (random walk, read at 1 s), the
flicker floor 0.664 B (slope 0) and slope +1/2 (rate random walk, read at 3 s), each over the tau
range it was fitted on, plus the joint white + Gauss-Markov + rate-random-walk model.
The PNG is written to .OUT.<16 hex>.tmp and renamed, so a reader never sees half a file.
Usage: allan_plot.py --csv allan.csv --json allan.json --out allan.png
Exit status: 0 done; 2 a file missing, malformed or without a row (one message names it); 1 the rest.
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import result_files  # noqa: E402


class InputError(RuntimeError):
    """allan.csv or allan.json is missing or not what insmc allan writes; the message names it."""

DEG = math.pi / 180.0
G0 = 9.80665  # standard gravity: the g of mg
# SI -> plotted unit
TO_PLOT = {"gyro": 1.0 / (DEG / 3600.0), "accel": 1.0 / (1e-3 * G0)}
UNIT = {"gyro": "deg/h", "accel": "mg"}
COLOURS = {"x": "tab:blue", "y": "tab:orange", "z": "tab:green"}


def read_csv(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    if not rows:
        raise InputError(f"{path}: no rows: no Allan deviation point to draw")
    try:
        return {k: [float(r[k]) for r in rows] for k in rows[0]}
    except (TypeError, ValueError) as e:
        raise InputError(f"{path}: not a number in a row ({e})") from e


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    except json.JSONDecodeError as e:
        raise InputError(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from e
    if not isinstance(data, dict) or not isinstance(data.get("gyro"), dict) or not isinstance(data.get("accel"), dict):
        raise InputError(f"{path}: no 'gyro' and 'accel' fits: not the allan.json of insmc allan")
    return data


def gm_avar(sigma, tc, tau):
    # First-order Gauss-Markov AVAR (analysis/allan.hpp), q = 2 sigma^2 / T_c.
    x = tau / tc
    if x < 1e-4:
        return 2.0 * sigma * sigma / tc * tau / 3.0
    q = 2.0 * sigma * sigma / tc
    return q * tc * tc / tau * (1.0 - (3.0 - 4.0 * math.exp(-x) + math.exp(-2.0 * x)) / (2.0 * x))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    try:
        return plot(args)
    except InputError as e:
        print(f"allan_plot.py: {e}", file=sys.stderr)
        return 2
    except (KeyError, IndexError, TypeError, ValueError) as e:
        print(f"allan_plot.py: {args.csv}, {args.json}: not the files of insmc allan ({type(e).__name__}: {e})",
              file=sys.stderr)
        return 2


def plot(args):
    data = read_csv(args.csv)
    fits = read_json(args.json)
    tau = data["tau_s"]
    conf = 100.0 * fits.get("confidence", 0.683)

    fig, panels = plt.subplots(1, 2, figsize=(13, 5.5))
    for panel, sensor in zip(panels, ("gyro", "accel")):
        k = TO_PLOT[sensor]
        unit_si = "rad_s" if sensor == "gyro" else "mps2"
        rw_key = "angle_random_walk" if sensor == "gyro" else "velocity_random_walk"
        for axis in ("x", "y", "z"):
            c = COLOURS[axis]
            p = f"{sensor}_{axis}_"
            adev = [v * k for v in data[p + "adev_" + unit_si]]
            lo = [v * k for v in data[p + "adev_lo_" + unit_si]]
            hi = [v * k for v in data[p + "adev_hi_" + unit_si]]
            panel.loglog(tau, adev, color=c, lw=1.6, label=f"{axis} axis")
            panel.fill_between(tau, lo, hi, color=c, alpha=0.2, lw=0)
            f = fits[sensor][axis]
            # The fitted lines over the tau range each was fitted on, extended to the reading tau.
            rw = f[rw_key]
            if rw.get("valid"):
                n = rw["si"]["value"]
                t0, t1 = min(rw["fit_tau_min_s"], 1.0), max(rw["fit_tau_max_s"], 1.0)
                ts = [t0, t1]
                panel.loglog(ts, [n / math.sqrt(t) * k for t in ts], color=c, ls="--", lw=1)
                panel.plot([1.0], [n * k], marker="o", color=c, ms=4)
            fl = f["bias_instability_floor"]
            if fl.get("valid"):
                b = 0.664 * fl["si"]["value"] * k
                t = fl["tau_s"]
                panel.loglog([t / 3.0, t * 3.0], [b, b], color=c, ls=":", lw=1.2)
            rrw = f["rate_random_walk"]
            if rrw.get("valid"):
                kk = rrw["si"]["value"]
                t0, t1 = min(rrw["fit_tau_min_s"], 3.0), rrw["fit_tau_max_s"]
                ts = [t0, t1]
                panel.loglog(ts, [kk * math.sqrt(t / 3.0) * k for t in ts], color=c, ls="-.", lw=1)
                panel.plot([3.0], [kk * k], marker="s", color=c, ms=4)
            j = f["joint_fit"]
            if j.get("valid"):
                model = [math.sqrt(j["white_si"] ** 2 / t + gm_avar(j["gm_sigma_si"], j["gm_tau_s"], t)
                                   + j["rrw_si"] ** 2 * t / 3.0) * k for t in tau]
                panel.loglog(tau, model, color=c, lw=0.8, alpha=0.8, ls=(0, (1, 1)))
        panel.set_xlabel("cluster time tau [s]")
        panel.set_ylabel(f"Allan deviation [{UNIT[sensor]}]")
        panel.set_title(f"{sensor}: overlapping Allan deviation, {conf:.3g} % confidence band")
        panel.grid(True, which="both", alpha=0.3)
        # One legend entry per line style rather than per axis and style.
        for ls, name in (("--", "slope -1/2 (random walk, o at 1 s)"), (":", "floor 0.664 B (slope 0)"),
                         ("-.", "slope +1/2 (rate random walk, [] at 3 s)"), ((0, (1, 1)), "joint fit")):
            panel.plot([], [], color="0.3", ls=ls, lw=1, label=name)
        panel.legend(fontsize=7, ncol=2)
    fig.suptitle(f"{os.path.basename(fits.get('file', ''))}: {fits.get('samples', 0)} samples, "
                 f"dt {fits.get('dt_s', 0):.4g} s")
    fig.tight_layout()
    tmp = result_files.temporary_for(args.out)
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, args.out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
