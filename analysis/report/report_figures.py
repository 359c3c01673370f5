"""The report's figures, one matplotlib figure per PNG (Agg backend, no display needed).

Every function takes report_data.Results and returns a list of (file name, title, caption) for the
PNGs it wrote into the result directory. Axes: time in s from the scenario start, positions in m
east / north of the truth's first sample, errors estimate minus truth.
"""

import math
import os

import result_files

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110
plt.rcParams.update({
    "font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9,
    "figure.titlesize": 13, "axes.grid": True, "grid.alpha": 0.3,
})

# One colour per estimator, the same in every figure.
COLOURS = {
    "ekf15_full": "tab:red", "ekf15_paper": "tab:orange", "ekf9_paper": "tab:purple", "ekf9_full": "tab:brown",
    "ekf18_gps": "tab:pink", "ekf21_sf": "tab:olive", "ekf24": "tab:cyan", "ekf27_gs": "tab:brown",
    "ekf33": "darkviolet", "ins_only": "tab:blue", "gps_only": "tab:green",
}
OUTAGE_COLOUR = "#f2c14e"


def colour(name):
    return COLOURS.get(name, "tab:gray")


def _save(fig, res, name):
    """Atomic: draw into .NAME.<16 hex>.tmp, then rename over NAME; listed in report_files.json
    first, so the next run into the directory removes it even if the report dies here."""
    path = os.path.join(res.dir, name)
    if res.report_files is not None:
        res.report_files.add(name)
    tmp = result_files.temporary_for(path)
    try:
        fig.savefig(tmp, dpi=DPI, format="png")
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return name


def shade_outages(ax, res, label=True):
    for i, (start, duration) in enumerate(res.outages):
        ax.axvspan(start, start + duration, color=OUTAGE_COLOUR, alpha=0.35, lw=0,
                   label="GPS outage" if (label and i == 0) else None)


def _finite(*arrays):
    m = np.ones_like(arrays[0], dtype=bool)
    for a in arrays:
        m &= np.isfinite(a)
    return m


def _in_outage(res, t):
    m = np.zeros_like(t, dtype=bool)
    for start, duration in res.outages:
        m |= (t >= start) & (t < start + duration)
    return m


# ---- Figure 1: trajectory of trial 0 ----

def _trajectory_plot(res, estimators, file_name, title, caption):
    tr = res.trajectory
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    truth = tr.where("estimator", res.estimators[0])
    t = truth["t_s"]
    ax.plot(truth["true_e_m"], truth["true_n_m"], color="black", lw=1.6, label="truth", zorder=3)
    fx = res.fixes
    ax.plot(fx["e_m"], fx["n_m"], ".", color="tab:green", ms=3.5, alpha=0.7, label="GPS fixes", zorder=2)
    for name in estimators:
        e = tr.where("estimator", name)
        ax.plot(e["est_e_m"], e["est_n_m"], color=colour(name), lw=1.2, label=name, zorder=4)
        # The estimate through each outage, drawn thicker so the coasting is visible.
        m = _in_outage(res, e["t_s"])
        if m.any():
            ax.plot(np.where(m, e["est_e_m"], np.nan), np.where(m, e["est_n_m"], np.nan), color=colour(name),
                    lw=3.0, alpha=0.8, zorder=4)
    m = _in_outage(res, t)
    if m.any():
        ax.plot(np.where(m, truth["true_e_m"], np.nan), np.where(m, truth["true_n_m"], np.nan),
                color=OUTAGE_COLOUR, lw=7, alpha=0.8, zorder=1, label="truth during GPS outages")
    ax.plot([0], [0], "k^", ms=8, label="start", zorder=5)
    # When the estimate runs far beyond the drive (free inertial), the truth shrinks to a dot: show
    # the drive itself in an inset at its own scale.
    te, tn = truth["true_e_m"], truth["true_n_m"]
    span_truth = max(np.nanmax(te) - np.nanmin(te), np.nanmax(tn) - np.nanmin(tn), 1.0)
    span_all = max(np.nanmax(np.abs(tr.where("estimator", n)["est_e_m"])) for n in estimators)
    span_all = max(span_all, max(np.nanmax(np.abs(tr.where("estimator", n)["est_n_m"])) for n in estimators))
    if span_all > 20 * span_truth:
        # Put it in the corner farthest from every plotted point (axes fractions).
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        pts = [(np.concatenate([te] + [tr.where("estimator", n)["est_e_m"] for n in estimators]) - x0) / (x1 - x0),
               (np.concatenate([tn] + [tr.where("estimator", n)["est_n_m"] for n in estimators]) - y0) / (y1 - y0)]
        corners = [(0.06, 0.06), (0.58, 0.06), (0.06, 0.56), (0.58, 0.56)]
        def clearance(c):
            cx, cy = c[0] + 0.18, c[1] + 0.18
            return np.nanmin(np.maximum(np.abs(pts[0] - cx), np.abs(pts[1] - cy)))
        best = max(corners, key=clearance)
        ins = ax.inset_axes([best[0], best[1], 0.36, 0.36])
        ins.plot(te, tn, color="black", lw=1.4)
        ins.plot(fx["e_m"], fx["n_m"], ".", color="tab:green", ms=2.5, alpha=0.7)
        for name in estimators:
            e = tr.where("estimator", name)
            ins.plot(e["est_e_m"], e["est_n_m"], color=colour(name), lw=1.0)
        pad = 0.15 * span_truth + 5.0
        ins.set_xlim(np.nanmin(te) - pad, np.nanmax(te) + pad)
        ins.set_ylim(np.nanmin(tn) - pad, np.nanmax(tn) + pad)
        ins.set_aspect("equal", adjustable="datalim")
        ins.set_title("the drive at its own scale [m]", fontsize=8)
        ins.tick_params(labelsize=7)
    ax.set_xlabel("east from start [m]")
    ax.set_ylabel("north from start [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title)
    ax.legend(loc="best")
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.09, top=0.93)
    return (_save(fig, res, file_name), title, caption)


def trajectory_figures(res):
    out = []
    trial = res.summary.get("trajectory_trial", 0)
    integ = res.integrated()
    if integ:
        out.append(_trajectory_plot(
            res, integ[:1], "fig1_trajectory_integrated.png",
            f"Trajectory, trial {trial}: integrated {integ[0]} against truth and GPS",
            "The integrated solution follows the GPS fixes and the truth"
            + ("; thick segments are GPS outages, where it coasts on the inertial solution" if res.outages else "")
            + " (the paper's figure 6)."))
    if "ins_only" in res.estimators:
        out.append(_trajectory_plot(
            res, ["ins_only"], "fig1_trajectory_ins_only.png",
            f"Trajectory, trial {trial}: INS only (free inertial) against truth and GPS",
            "Free-inertial solution from the aligned start: its error grows without bound "
            "(the paper's figure 5)."))
    # Figures 3-4 of the paper: east and north against time.
    tr = res.trajectory
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    truth = tr.where("estimator", res.estimators[0])
    for ax, axis, label in ((axes[0], "e", "east"), (axes[1], "n", "north")):
        shade_outages(ax, res)
        ax.plot(truth["t_s"], truth[f"true_{axis}_m"], color="black", lw=1.5, label="truth")
        ax.plot(res.fixes["t_s"], res.fixes[f"{axis}_m"], ".", color="tab:green", ms=3, label="GPS fixes")
        for name in (["ins_only"] if "ins_only" in res.estimators else []) + integ[:1]:
            e = tr.where("estimator", name)
            ax.plot(e["t_s"], e[f"est_{axis}_m"], color=colour(name), lw=1.2, label=name)
        ax.set_ylabel(f"{label} from start [m]")
        lo, hi = np.nanmin(truth[f"true_{axis}_m"]), np.nanmax(truth[f"true_{axis}_m"])
        pad = max(20.0, 0.3 * (hi - lo))
        if "ins_only" in res.estimators:
            # INS only leaves the picture within a minute; keep the truth readable and say so.
            ax.set_ylim(lo - pad, hi + pad)
    axes[0].legend(loc="upper left", ncol=3)
    axes[0].set_title(f"Position against time, trial {trial} (y range clipped to the truth's)")
    axes[1].set_xlabel("time from scenario start [s]")
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.08, top=0.94, hspace=0.08)
    out.append((_save(fig, res, "fig1_position_time.png"), f"Position against time, trial {trial}",
                "East and north of the INS-only and the integrated solutions against the truth and the GPS "
                "fixes (the paper's figures 3 and 4). The y range is that of the truth, so INS only runs off it."))
    return out


# ---- Figure 2: RMS error and filter 3-sigma ----

def error_figures(res):
    out = []
    ep = res.epochs
    panels = [("rms_pos_h_m", "sigma_pos_h_m", "horizontal position [m]"),
              ("rms_pos_v_m", "sigma_pos_v_m", "vertical position [m]"),
              ("rms_vel_mps", "sigma_vel_mps", "velocity (norm) [m/s]"),
              ("rms_att_deg", "sigma_att_deg", "attitude (norm) [deg]")]
    for name in res.estimators:
        e = ep.where("estimator", name)
        t = e["t_s"]
        fig, axes = plt.subplots(len(panels), 1, figsize=(10, 9), sharex=True)
        for ax, (rms, sig, label) in zip(axes, panels):
            shade_outages(ax, res)
            r, s = e[rms], e[sig]
            if np.isfinite(r).any():
                ax.plot(t, r, color=colour(name), lw=1.3, label=f"RMS error across {res.summary['trials']} trials")
            if np.isfinite(s).any():
                ax.plot(t, 3 * s, color="black", lw=1.0, ls="--", label="filter 3-sigma (RMS over trials)")
            if not np.isfinite(r).any() and not np.isfinite(s).any():
                ax.text(0.5, 0.5, f"{name} has no {label.split(' [')[0]}", transform=ax.transAxes, ha="center")
            ax.set_ylabel(label)
            ax.set_ylim(bottom=0)
        axes[0].legend(loc="upper left", ncol=3)
        axes[-1].set_xlabel("time from scenario start [s]")
        title = f"Errors of {name}: RMS across trials and the filter's 3-sigma"
        fig.suptitle(title)
        fig.subplots_adjust(left=0.09, right=0.98, bottom=0.06, top=0.94, hspace=0.1)
        caption = ("A consistent filter keeps the RMS error below its 3-sigma line, at about a third of it. "
                   "Shaded: GPS outages.")
        if name == "gps_only":
            caption = "GPS only: the fix held between updates, with the receiver's reported sigma; no attitude."
        elif name == "ins_only":
            caption = ("INS only: free inertial; its 3-sigma is the 15-state covariance propagated without "
                       "updates.")
        out.append((_save(fig, res, f"fig2_errors_{name}.png"), title, caption))
    return out


# ---- Figure 3: ANEES and ANIS ----

def consistency_figures(res):
    out = []
    ep = res.epochs
    trials = res.summary["trials"]
    for name in res.estimators:
        e = ep.where("estimator", name)
        t = e["t_s"]
        has_nis = np.isfinite(e["anis"]).any()
        rows = [("anees_state", "ANEES, whole state")]
        if has_nis:
            rows.append(("anis", "ANIS, GPS updates"))
        fig, axes = plt.subplots(len(rows), 1, figsize=(10, 3.4 * len(rows) + 0.6), sharex=True, squeeze=False)
        for ax, (col, label) in zip(axes[:, 0], rows):
            shade_outages(ax, res)
            v, lo, hi = e[col], e[col + "_lo"], e[col + "_hi"]
            m = _finite(lo, hi)
            ax.fill_between(t, np.where(m, lo, np.nan), np.where(m, hi, np.nan), color="tab:gray", alpha=0.3,
                            lw=0, label="95 % chi-square band")
            dof = e[col + "_dof"]
            dof_text = f"{np.nanmedian(dof):g}" if np.isfinite(dof).any() else "?"
            ax.plot(t, v, color=colour(name), lw=1.1, label=f"{label} (dof {dof_text} per run)")
            if np.isfinite(v).any() and np.nanmax(v) / max(np.nanmin(v[v > 0]) if (v > 0).any() else 1, 1e-12) > 50:
                ax.set_yscale("log")
            ax.set_ylabel(f"{label.split(',')[0]} [-]")
            ax.legend(loc="upper left", ncol=3)
        axes[-1, 0].set_xlabel("time from scenario start [s]")
        title = f"Consistency of {name}: ANEES and ANIS over {trials} trials"
        fig.suptitle(title)
        fig.subplots_adjust(left=0.09, right=0.98, bottom=0.13 if len(rows) == 1 else 0.08,
                            top=0.86 if len(rows) == 1 else 0.92, hspace=0.12)
        out.append((_save(fig, res, f"fig3_consistency_{name}.png"), title,
                    "Inside the grey band: the filter's covariance matches its errors (Bar-Shalom et al. 2001, "
                    "sec. 5.4). Above it: the filter is over-confident; below: too cautious. Shaded: GPS outages."))
    return out


# ---- Figure 4: outage drift ----

def drift_figure(res):
    cv = res.curves
    names = [n for n in res.estimators if (cv["estimator"].astype(str) == n).any()]
    if not names:
        return []
    ncols = 2 if len(names) > 1 else 1
    nrows = math.ceil(len(names) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(11, 3.6 * nrows + 0.6), squeeze=False)
    durations = sorted({d for _, d in res.outages})
    cmap = plt.get_cmap("viridis")
    for k, name in enumerate(names):
        ax = axes[k // ncols, k % ncols]
        c = cv.where("estimator", name)
        for w in sorted(set(c["window"].astype(int))):
            cw = c.select(c["window"].astype(int) == w)
            d = cw["duration_s"][0]
            col = cmap(durations.index(d) / max(1, len(durations) - 1) * 0.85)
            off = cw["offset_s"]
            ax.fill_between(off, cw["p50_m"], cw["p95_m"], color=col, alpha=0.25, lw=0)
            ax.plot(off, cw["p50_m"], color=col, lw=1.5, label=f"{d:g} s outage at {cw['start_s'][0]:g} s")
            ax.plot(off, cw["p95_m"], color=col, lw=1.0, ls="--")
        ax.set_title(name)
        ax.set_xlabel("time into the outage [s]")
        ax.set_ylabel("horizontal error [m]")
        ax.set_ylim(bottom=0)
        ax.legend(loc="upper left", fontsize=8)
    for k in range(len(names), nrows * ncols):
        axes[k // ncols, k % ncols].set_visible(False)
    title = (f"Drift during GPS outages: horizontal error across {res.summary['trials']} trials "
             "(solid P50, dashed P95)")
    fig.suptitle(title)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1 if nrows == 1 else 0.07, top=0.86 if nrows == 1 else 0.92,
                        hspace=0.35, wspace=0.2)
    return [(_save(fig, res, "fig4_outage_drift.png"), title,
             "Solid: median across trials; dashed: 95th percentile; the band between them holds the middle 45 % "
             "to 95 % of the trials. Offset 0 is the first epoch without GPS.")]


# ---- Figure 5: sensor-error states ----

def state_panel(ax, res, name, trial, t, err, sig, t_epochs, rms):
    """One state's panel: one trial's estimate minus truth inside its 3-sigma band, and the RMS
    across trials."""
    ax.fill_between(t, -3 * sig, 3 * sig, color="tab:gray", alpha=0.25, lw=0, label=f"+-3 sigma, trial {trial}")
    ax.plot(t, err, color=colour(name), lw=1.1, label=f"estimate - truth, trial {trial}")
    ax.plot(t_epochs, rms, color="black", lw=0.9, ls=":", label=f"RMS across {res.summary['trials']} trials")


def sensor_figures(res):
    out = []
    tr, ep = res.trajectory, res.epochs
    trial = res.summary.get("trajectory_trial", 0)
    for name in res.sensor_estimators():
        e = tr.where("estimator", name)
        s = ep.where("estimator", name)
        t = e["t_s"]
        fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
        for row, (kind, unit, label) in enumerate((("gyro", "dph", "gyro drift [deg/h]"),
                                                    ("accel", "mg", "accel bias [mg]"))):
            for c, axis in enumerate("xyz"):
                ax = axes[row, c]
                shade_outages(ax, res, label=(row == 0 and c == 0))
                state_panel(ax, res, name, trial, t, e[f"{kind}_err_{axis}_{unit}"], e[f"{kind}_sigma_{axis}_{unit}"],
                            s["t_s"], s[f"rms_{kind}_{axis}_{unit}"])
                ax.set_title(f"{axis} ({'body right' if axis == 'x' else 'body forward' if axis == 'y' else 'body up'})")
                if c == 0:
                    ax.set_ylabel(label)
                if row == 1:
                    ax.set_xlabel("time [s]")
        axes[0, 0].legend(loc="upper right", fontsize=8)
        title = f"Sensor-error states of {name}: estimate minus truth with 3-sigma"
        fig.suptitle(title)
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.08, top=0.9, hspace=0.25, wspace=0.22)
        out.append((_save(fig, res, f"fig5_sensor_errors_{name}.png"), title,
                    "The gyro drift and accelerometer bias estimates converge where the motion makes them "
                    "observable (turns, accelerations); the error should stay inside the grey 3-sigma band."))
    return out


# ---- Figure 6: the optional layout blocks (GPS error, scale factors, g-sensitivity) ----

LAYOUT_ROWS = {
    "gps": [("gps_err_{a}_m", "gps_sigma_{a}_m", "rms_gps_err_{a}_m", "enu", "GPS error [m]")],
    "scale": [("gyro_sf_err_{a}_ppm", "gyro_sf_sigma_{a}_ppm", "rms_gyro_sf_{a}_ppm", "xyz", "gyro scale factor [ppm]"),
              ("accel_sf_err_{a}_ppm", "accel_sf_sigma_{a}_ppm", "rms_accel_sf_{a}_ppm", "xyz", "accel scale factor [ppm]")],
    # The g-sensitivity's largest terms in a car: the gyro axes against the forward and lateral force.
    "gsens": [("gyro_gs_err_{a}_dphpg", "gyro_gs_sigma_{a}_dphpg", "rms_gyro_gs_{a}_dphpg", ("xx", "xy", "zx"),
               "g-sensitivity [deg/h/g]"),
              ("gyro_gs_err_{a}_dphpg", "gyro_gs_sigma_{a}_dphpg", "rms_gyro_gs_{a}_dphpg", ("zy", "yx", "yy"),
               "g-sensitivity [deg/h/g]")],
}


def layout_figures(res):
    """Each added state's estimate minus truth with 3 sigma (one trial) and its RMS across trials."""
    out = []
    tr, ep = res.trajectory, res.epochs
    trial = res.summary.get("trajectory_trial", 0)
    for name in res.sensor_estimators():
        blocks = res.layout_blocks(name)
        if not blocks:
            continue
        rows = [r for b in blocks for r in LAYOUT_ROWS[b]]
        e = tr.where("estimator", name)
        s = ep.where("estimator", name)
        t = e["t_s"]
        fig, axes = plt.subplots(len(rows), 3, figsize=(12, 2.6 * len(rows) + 1.0), sharex=True, squeeze=False)
        for r, (err_c, sig_c, rms_c, axes_names, label) in enumerate(rows):
            for c, a in enumerate(axes_names):
                ax = axes[r, c]
                shade_outages(ax, res, label=(r == 0 and c == 0))
                state_panel(ax, res, name, trial, t, e[err_c.format(a=a)], e[sig_c.format(a=a)], s["t_s"],
                            s[rms_c.format(a=a)])
                ax.set_title(f"{label.split(' [')[0]} {a}")
                if c == 0:
                    ax.set_ylabel(label)
                if r == len(rows) - 1:
                    ax.set_xlabel("time [s]")
        axes[0, 0].legend(loc="upper right", fontsize=8)
        title = f"Added states of {name}: estimate minus truth with 3-sigma"
        fig.suptitle(title)
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.92, hspace=0.35, wspace=0.22)
        out.append((_save(fig, res, f"fig6_layout_states_{name}.png"), title,
                    "The states a larger layout adds (nav/error_state.hpp): the receiver's Gauss-Markov error, "
                    "the scale factors, the gyro g-sensitivity. Where the motion makes one observable its "
                    "sigma falls; the error should stay inside the grey 3-sigma band, and the RMS across "
                    "trials should follow the sigma."))
    return out


def all_figures(res):
    """(section, [(file, title, caption), ...]) in report order."""
    return [
        ("Trajectory", trajectory_figures(res)),
        ("Errors", error_figures(res)),
        ("Consistency", consistency_figures(res)),
        ("Outage drift", drift_figure(res)),
        ("Sensor-error states", sensor_figures(res)),
        ("Added states of the larger layouts", layout_figures(res)),
    ]
