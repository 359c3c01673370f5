#!/usr/bin/python3
"""The HTML report of one `insmc run`: /usr/bin/python3 analysis/report/report.py RESULTS_DIR

Reads only the files in RESULTS_DIR (summary.json, epochs.csv, outage_curves.csv, trajectory.csv,
gps_fixes.csv; results/README.md), never re-simulates, and writes RESULTS_DIR/report.html (one
self-contained file, every image embedded as a base64 data URI) and the figures' PNGs beside it.
Every file is written as .NAME.<16 hex>.tmp and renamed, so a visible report.html is complete, and
entered in RESULTS_DIR/report_files.json before it is written, so the next `insmc run` into the
directory removes exactly the report's files.

The directory must hold one complete run: summary.json, and every file its manifest lists with
the size and hash it records (report_data.py). summary.json's "warnings" (code, message,
estimator, count) are shown in a box at the top of the page; without any there is no box.

Every number in a table cell carries data-key (its path in summary.json, e.g.
"estimators[0].epochs.anees_inside.state.all.fraction") and data-value (the exact value), so a
reader, or tests/report/, can check the table against summary.json.

Exit status: 0 done; 2 the directory does not hold a complete run, or a result file is missing,
another run's, truncated, malformed or empty (one message names the directory and what); 1
anything else (one message; INSMC_REPORT_TRACEBACK=1 shows the traceback).
"""

import base64
import html
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import report_data  # noqa: E402
import report_figures  # noqa: E402
import result_files  # noqa: E402

# The paper's Table 1 (Marei & Ibrahim; /work/shared/references.md "The paper"): end points.
PAPER_TABLE1 = [
    ("INS only", "IMU 20 ms", 30.32560, 31.55968),
    ("GPS only", "GPS 1 s", 30.09489, 31.37675),
    ("INS/GPS integrated", "IMU 20 ms / GPS 1 s", 30.09489, 31.37675),
]
# A consistent filter's ANEES is inside its 95 % band on 95 % of epochs; ANEES at neighbouring
# epochs are strongly correlated, so the fraction over one run scatters far more than a binomial
# would. 90 % and 50 % are the report's (lenient) thresholds for the words below.
CONSISTENT_FRACTION = 0.90
MARGINAL_FRACTION = 0.50

CSS = """
body { font-family: 'DejaVu Sans', Arial, sans-serif; margin: 24px auto; max-width: 1250px; color: #222;
       line-height: 1.4; }
h1 { font-size: 24px; margin-bottom: 4px; } h2 { font-size: 19px; margin-top: 32px; border-bottom: 2px solid #ccc; }
h3 { font-size: 15px; margin-bottom: 4px; }
table { border-collapse: collapse; margin: 8px 0 4px 0; font-size: 13px; }
th, td { border: 1px solid #bbb; padding: 3px 6px; }
div.wide { overflow-x: auto; max-width: 100%; }
th { background: #eef1f5; text-align: center; }
td.num { white-space: nowrap; text-align: right; font-family: 'DejaVu Sans Mono', monospace; }
td.ok { background: #e3f4e1; } td.warn { background: #fff2cc; } td.bad { background: #f8d7d5; }
p.note { color: #444; font-size: 13px; max-width: 1000px; margin: 4px 0 12px 0; }
figure { margin: 12px 0 26px 0; } figcaption { font-size: 13px; color: #444; max-width: 1000px; }
img { max-width: 100%; border: 1px solid #ddd; }
.facts td:first-child { font-weight: bold; background: #f7f7f7; }
div.warnings { border: 3px solid #c0392b; background: #fdecea; padding: 4px 16px 8px 16px; margin: 12px 0 16px 0; }
div.warnings h2 { color: #a02a1e; border-bottom: none; margin-top: 8px; }
div.warnings li { margin: 4px 0; }
nav a { margin-right: 14px; }
"""


def esc(s):
    return html.escape(str(s), quote=True)


def fmt(v, digits=2):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, str):
        return v
    if isinstance(v, bool) or isinstance(v, int):
        return f"{v:d}"
    a = abs(v)
    if a != 0 and (a >= 1e6 or a < 10 ** -digits):
        return f"{v:.{digits + 1}g}"
    return f"{v:.{digits}f}"


def lookup(summary, key):
    """summary.json value at a path like 'estimators[2].epochs.anis_inside.all.fraction'."""
    node = summary
    for part in key.replace("]", "").split("."):
        name, _, idx = part.partition("[")
        if name:
            node = node[name]
        if idx:
            node = node[int(idx)]
    return node


class Cell:
    """A table cell tied to summary.json: shown as text, with its key and exact value."""

    def __init__(self, summary, key, digits=2, percent=False, unit="", css=""):
        self.key, self.value = key, lookup(summary, key)
        v = self.value
        if percent and v is not None:
            self.text = f"{100.0 * v:.1f} %"
        else:
            self.text = fmt(v, digits) + (f" {unit}" if unit and v is not None else "")
        self.css = css

    def html(self):
        value = "" if self.value is None else repr(self.value)
        return (f'<td class="num {self.css}" data-key="{esc(self.key)}" data-value="{esc(value)}">'
                f"{esc(self.text)}</td>")


def td(text, css=""):
    return f'<td class="{css}">{esc(text)}</td>' if css else f"<td>{esc(text)}</td>"


def table(table_id, head_rows, body_rows, caption=None):
    # Wide tables (the outage table has 13 columns) scroll inside the page instead of spilling out.
    out = [f'<div class="wide"><table id="{table_id}">']
    if caption:
        out.append(f"<caption>{esc(caption)}</caption>")
    for hr in head_rows:
        out.append("<tr>" + "".join(hr) + "</tr>")
    for br in body_rows:
        out.append("<tr>" + "".join(c.html() if isinstance(c, Cell) else c for c in br) + "</tr>")
    out.append("</table></div>")
    return "\n".join(out)


def th(text, colspan=1, rowspan=1):
    attrs = (f' colspan="{colspan}"' if colspan > 1 else "") + (f' rowspan="{rowspan}"' if rowspan > 1 else "")
    return f"<th{attrs}>{esc(text)}</th>"


# ---- Words ----

def verdict(fraction, above, below):
    """Plain words for the fraction of epochs whose ANEES / ANIS is inside the 95 % band."""
    if fraction is None:
        return "no statistic (no covariance or no updates)", ""
    side = ("over-confident: errors larger than its covariance says" if above >= below
            else "too cautious: covariance larger than its errors")
    pct = f"{100 * fraction:.1f} % of epochs inside the 95 % band"
    if fraction >= CONSISTENT_FRACTION:
        return f"{pct}: consistent", "ok"
    if fraction >= MARGINAL_FRACTION:
        return f"{pct}: marginal, {side}", "warn"
    return f"{pct}: inconsistent, {side}", "bad"


def short_verdict(fraction, above, below):
    if fraction is None:
        return "n/a"
    side = "over-confident" if above >= below else "too cautious"
    if fraction >= CONSISTENT_FRACTION:
        return "consistent"
    return ("marginal, " if fraction >= MARGINAL_FRACTION else "inconsistent, ") + side


def outside_counts(res, name, col):
    e = res.epochs.where("estimator", name)
    v, lo, hi = e[col], e[col + "_lo"], e[col + "_hi"]
    m = np.isfinite(v) & np.isfinite(lo) & np.isfinite(hi)
    return int(np.count_nonzero(v[m] > hi[m])), int(np.count_nonzero(v[m] < lo[m]))


# ---- Tables ----

def table1_html(res):
    s = res.summary
    if "table1" not in s:
        return ""
    rows = []
    for i, r in enumerate(s["table1"]):
        k = f"table1[{i}]"
        rows.append([td(r["estimator"]), td(r["rate"]), Cell(s, k + ".start_lat_deg", 6), Cell(s, k + ".start_lon_deg", 6),
                     Cell(s, k + ".median_end_lat_deg", 6), Cell(s, k + ".median_end_lon_deg", 6),
                     Cell(s, k + ".median_end_err_m", 1), Cell(s, k + ".median_rms_err_m", 1)])
    head = [[th("estimator"), th("rate"), th("start lat [deg]"), th("start lon [deg]"), th("median end lat [deg]"),
             th("median end lon [deg]"), th("median end error [m]"), th("median RMS error [m]")]]
    out = [table("table1", head, rows)]
    paper_rows = [[td(n), td(rate), f'<td class="num ref">{lat:.5f}</td>', f'<td class="num ref">{lon:.5f}</td>']
                  for n, rate, lat, lon in PAPER_TABLE1]
    out.append("<h3>The paper's Table 1 (Marei &amp; Ibrahim), for comparison</h3>")
    out.append(table("table1-paper", [[th("system"), th("rate"), th("end lat [deg]"), th("end lon [deg]")]], paper_rows))
    words = []
    t1 = {r["estimator"]: r for r in s["table1"]}
    if "ins_only" in t1 and t1["ins_only"]["median_end_err_m"] is not None:
        words.append(f"INS only ends a median {t1['ins_only']['median_end_err_m'] / 1000:.1f} km from the true end "
                     "(the paper's INS-only run ended 31.1 km off): free inertial navigation with this MEMS IMU "
                     "drifts tens of km in three minutes, as in the paper.")
    words.append("The end latitude and longitude are medians taken per coordinate: where the trials scatter "
                 "in every direction (INS only) they sit near the truth although a typical trial misses it by "
                 "the median end error, which is the figure to compare with the paper's single run.")
    best = [n for n in res.integrated() if n in t1 and t1[n]["median_end_err_m"] is not None]
    if best:
        n = best[0]
        words.append(f"The integrated {n} ends a median {t1[n]['median_end_err_m']:.1f} m from the truth, "
                     + (f"GPS only {t1['gps_only']['median_end_err_m']:.1f} m; " if "gps_only" in t1 else "")
                     + "the paper's integrated and GPS-only end points agree to 1e-5 deg (about 1 m).")
    out.append('<p class="note">' + " ".join(esc(w) for w in words) + "</p>")
    return "\n".join(out)


def outage_table_html(res):
    s = res.summary
    present = {c["checkpoint"] for e in s["estimators"] for w in e["outages"]["windows"] for c in w["checkpoints"]}
    labels = [lab for lab in ("10 s", "30 s", "60 s") if lab in present] + ["end"]
    head = [[th("estimator", rowspan=2), th("outage start [s]", rowspan=2), th("duration [s]", rowspan=2)]
            + [th(f"{lab} into the outage" if lab != "end" else "last epoch without GPS", colspan=3) for lab in labels],
            [th(x) for _ in labels for x in ("P50 [m]", "P95 [m]", "max [m]")]]
    rows = []
    for i, e in enumerate(s["estimators"]):
        for w_i, w in enumerate(e["outages"]["windows"]):
            k = f"estimators[{i}].outages.windows[{w_i}]"
            row = [td(e["name"]), Cell(s, k + ".start_s", 0), Cell(s, k + ".duration_s", 0)]
            cps = {c["checkpoint"]: j for j, c in enumerate(w["checkpoints"])}
            for lab in labels:
                if lab in cps:
                    ck = f"{k}.checkpoints[{cps[lab]}].horizontal"
                    row += [Cell(s, ck + ".p50_m", 2), Cell(s, ck + ".p95_m", 2), Cell(s, ck + ".max_m", 2)]
                else:
                    row += [td("-", "na")] * 3
            rows.append(row)
    if not rows:
        return "<p>No GPS outages in this scenario.</p>"
    note = ("Horizontal error across trials at fixed times into each outage (type-7 percentiles). "
            "Columns appear for the checkpoints some outage is long enough for. "
            "For scale, the literature's closed-form estimate for consumer MEMS at 15 m/s is roughly 2-3 m at 10 s, "
            "9-20 m at 30 s and 40-90 m at 60 s (references.md, accuracy anchors).")
    return table("table-outages", head, rows) + f'<p class="note">{esc(note)}</p>'


def estimator_table_html(res):
    s = res.summary
    head = [[th("estimator", rowspan=2), th("states", rowspan=2), th("mean RMS error over epochs", colspan=3),
             th("filter 1-sigma (RMS) over epochs", colspan=3), th("epochs with ANEES (state) inside 95 % band", colspan=3),
             th("ANIS inside", rowspan=2), th("reading", rowspan=2)],
            [th("horiz. [m]"), th("vel. [m/s]"), th("att. [deg]"), th("horiz. [m]"), th("vel. [m/s]"), th("att. [deg]"),
             th("all"), th("in outages"), th("with GPS")]]
    rows = []
    for i, e in enumerate(s["estimators"]):
        k = f"estimators[{i}].epochs"
        name = e["name"]
        frac = e["epochs"]["anees_inside"]["state"]["all"]["fraction"]
        above, below = outside_counts(res, name, "anees_state")
        words, css = verdict(frac, above, below)
        nis = e["epochs"]["anis_inside"]["all"]["fraction"]
        if nis is not None:
            a2, b2 = outside_counts(res, name, "anis")
            words += f"; ANIS: {short_verdict(nis, a2, b2)}"
        rows.append([td(name), Cell(s, f"estimators[{i}].states", 0),
                     Cell(s, k + ".mean_rms_over_epochs.pos_horizontal_m", 2),
                     Cell(s, k + ".mean_rms_over_epochs.vel_norm_mps", 3),
                     Cell(s, k + ".mean_rms_over_epochs.att_norm_deg", 3),
                     Cell(s, k + ".mean_sigma_rms_over_epochs.pos_horizontal_m", 2),
                     Cell(s, k + ".mean_sigma_rms_over_epochs.vel_norm_mps", 3),
                     Cell(s, k + ".mean_sigma_rms_over_epochs.att_norm_deg", 3),
                     Cell(s, k + ".anees_inside.state.all.fraction", percent=True, css=css),
                     Cell(s, k + ".anees_inside.state.in_outage.fraction", percent=True),
                     Cell(s, k + ".anees_inside.state.gps_available.fraction", percent=True),
                     Cell(s, k + ".anis_inside.all.fraction", percent=True),
                     td(words, css)])
    note = ("A consistent filter has its RMS error close to its 1-sigma and its ANEES inside the band on about 95 % "
            f"of epochs. Words: 'consistent' at {CONSISTENT_FRACTION:.0%} or more (neighbouring epochs are correlated, "
            f"so the fraction scatters more than a binomial), 'marginal' from {MARGINAL_FRACTION:.0%}, "
            "'inconsistent' below. ins_only's covariance is a 15-state filter that never updates; ekf9 filters "
            "ignore the sensor errors, so they are expected to be over-confident when those errors are present.")
    return table("table-estimators", head, rows) + f'<p class="note">{esc(note)}</p>'


BLOCKS = [("state", "whole state"), ("position", "position"), ("velocity", "velocity"), ("attitude", "attitude"),
          ("gyro", "gyro drift"), ("accel", "accel bias"), ("heading", "heading"), ("nis", "NIS")]


def trial_mean_cell(s, i, w_i, group):
    """The trial-mean NEES (NIS) of one window and group, coloured by its own t test at alpha 0.05."""
    e = s["estimators"][i]
    windows = e.get("trial_mean_consistency", [])
    if w_i >= len(windows) or group not in windows[w_i]["groups"]:
        return td("-", "na")
    g = windows[w_i]["groups"][group]
    css = "ok" if g["consistent"] else "bad"
    return Cell(s, f"estimators[{i}].trial_mean_consistency[{w_i}].groups.{group}.mean", 2, css=css)


def block_table_html(res):
    """Per estimator and block, the mean over trials of each trial's time-averaged NEES over the run."""
    s = res.summary
    if not any(e.get("trial_mean_consistency") for e in s["estimators"]):
        return ""
    head = [[th("estimator", rowspan=2)] + [th("trial-mean NEES over the whole run (its dof)", colspan=len(BLOCKS) - 1),
                                            th("trial-mean NIS", rowspan=2)],
            [th(label if k == 'state' else f"{label} (3)") for k, label in BLOCKS[:-1]]]
    rows = []
    for i, e in enumerate(s["estimators"]):
        rows.append([td(e["name"])] + [trial_mean_cell(s, i, 0, k) for k, _ in BLOCKS])
    note = ("For each trial the time average of its NEES over the run, then the mean over the trials: a consistent "
            "filter shows the block's dof (3; the whole state: 15 or 9, 6 for gps_only) and the NIS its update's (6). "
            "Green: inside the two-sided 95 % band of a Student t test from the trial-to-trial spread (capped at the "
            "largest spread a consistent filter can have); red: outside. The blocks show where an inconsistency "
            "sits: the gyro and accel blocks compare the bias states with the sensor's effective error "
            "(sim/effective_error.hpp).")
    return table("table-blocks", head, rows) + f'<p class="note">{esc(note)}</p>'


def window_table_html(res):
    """Per estimator and window (run, each outage, after each), the whole-state trial-mean NEES."""
    s = res.summary
    windows = next((e["trial_mean_consistency"] for e in s["estimators"] if e.get("trial_mean_consistency")), [])
    if len(windows) <= 1:
        return ""
    def label(w):
        n = w["window"]
        if n == "all":
            return "whole run"
        kind, idx = ("outage", n[6:]) if n.startswith("outage") else ("after outage", n[5:])
        return f"{kind} {idx} ({w['start_s']:.0f}-{w['end_s']:.0f} s)"
    head = [[th("estimator")] + [th(label(w)) for w in windows]]
    rows = [[td(e["name"])] + [trial_mean_cell(s, i, w_i, "state") for w_i in range(len(windows))]
            for i, e in enumerate(s["estimators"])]
    note = ("The whole-state trial-mean NEES in each window: the run, each outage, and the 40 s after GPS returns "
            "(where a linearised filter's second-order errors show). Colours as above.")
    return table("table-windows", head, rows) + f'<p class="note">{esc(note)}</p>'


def facts_html(res, report_s):
    s = res.summary
    run = s["run"]
    rows = [
        [td("scenario"), Cell(s, "scenario.name")],
        [td("scenario file"), Cell(s, "scenario.source_path")],
        [td("scenario content hash (FNV-1a 64)"), Cell(s, "scenario.content_hash")],
        [td("seed"), Cell(s, "seed", 0)],
        [td("trials"), Cell(s, "trials", 0)],
        [td("git commit"), Cell(s, "git_commit")],
        [td("threads"), Cell(s, "run.threads", 0)],
        [td("wall time of the trials [s]"), Cell(s, "run.wall_s", 2)],
        [td("CPU time of the trials [s]"), Cell(s, "run.cpu_s", 2)],
        [td("IMU epochs run (all trials)"), Cell(s, "imu_epochs", 0)],
        [td("IMU epochs / s / core"), Cell(s, "run.imu_epochs_per_s_per_core", 0)],
        [td("output interval [s]"), Cell(s, "output_dt_s", 3)],
        [td("covariance decimation [IMU samples]"), Cell(s, "covariance_decimation", 0)],
        [td("truth duration [s]"), Cell(s, "truth.duration_s", 2)],
    ]
    wall = run.get("wall_s") or 0
    rate = s["imu_epochs"] / wall if wall > 0 else float("nan")
    note = (f"{s['imu_epochs']} IMU epochs in {wall:.2f} s wall: {rate:.3g} epochs/s on {run.get('threads')} "
            f"thread(s). This report took {report_s:.1f} s to build from the result files alone.")
    return table("table-run", [[th("fact"), th("value")]], rows) + f'<p class="note">{esc(note)}</p>'


# ---- Warnings ----

def warnings_html(res):
    """summary.json's warnings, each {code, message, estimator, count}, in a box; "" without any."""
    if not res.warnings:
        return ""
    items = []
    for w in res.warnings:
        code, message = str(w.get("code") or "warning"), str(w.get("message") or "")
        about = []
        if w.get("estimator"):
            about.append(f"estimator {w['estimator']}")
        if isinstance(w.get("count"), int) and not isinstance(w.get("count"), bool):
            about.append(f"count {w['count']}")
        items.append(f'<li data-code="{esc(code)}"><b>{esc(code)}</b>'
                     + (f" ({esc('; '.join(about))})" if about else "") + f": {esc(message)}</li>")
    n = len(res.warnings)
    return (f'<div class="warnings" id="warnings" role="alert"><h2>{n} warning{"s" if n != 1 else ""} from the run'
            f"</h2><ul>{''.join(items)}</ul></div>")


# ---- Page ----

def write_atomic(path, text):
    result_files.write_atomic(path, text)


def build(out_dir):
    t0 = time.monotonic()
    res = report_data.Results(out_dir)
    # Listed before it is written, like every figure (report_figures._save).
    res.report_files = result_files.ReportFiles(res.dir, "report.py", res.run_id)
    res.report_files.add("report.html")
    sections = report_figures.all_figures(res)
    s = res.summary
    parts = []
    for title, figs in sections:
        if not figs:
            continue
        parts.append(f'<h2 id="{esc(title.lower().replace(" ", "-"))}">{esc(title)}</h2>')
        for file_name, fig_title, caption in figs:
            with open(os.path.join(res.dir, file_name), "rb") as f:
                data = base64.b64encode(f.read()).decode("ascii")
            parts.append(f'<figure id="{esc(file_name[:-4])}"><img alt="{esc(fig_title)}" '
                         f'src="data:image/png;base64,{data}"><figcaption><b>{esc(fig_title)}.</b> {esc(caption)} '
                         f'(<a href="{esc(file_name)}">{esc(file_name)}</a>)</figcaption></figure>')
    outage_words = ", ".join(f"{d:g} s at {t:g} s" for t, d in res.outages) or "none"
    desc = ""
    if res.without_rows:
        desc = (f"Not drawn: {', '.join(res.without_rows)}, which has no rows in epochs.csv or trajectory.csv "
                "(it never produced an output epoch).")
    head = [f"<h1>Monte Carlo report: {esc(res.name)}</h1>", warnings_html(res),
            f'<p class="note">{s["trials"]} trials, seed {s["seed"]}; estimators: {esc(", ".join(res.estimators))}; '
            f"GPS outages: {esc(outage_words)}. Errors are estimate minus truth in east/north/up; "
            f"trajectory and sensor-state figures show trial {s.get('trajectory_trial', 0)}. {desc}</p>",
            '<nav><a href="#tables">Tables</a>' + "".join(
                f'<a href="#{esc(t.lower().replace(" ", "-"))}">{esc(t)}</a>' for t, f in sections if f) + "</nav>"]
    tables = ['<h2 id="tables">Tables</h2>']
    t1 = table1_html(res)
    if t1:
        tables += ["<h3>Table 1: end points (medians over the trials)</h3>", t1]
    tables += ["<h3>Per-estimator summary</h3>", estimator_table_html(res)]
    blocks, wins = block_table_html(res), window_table_html(res)
    if blocks:
        tables += ["<h3>Consistency by block: trial-mean NEES and NIS</h3>", blocks]
    if wins:
        tables += ["<h3>Consistency by window: whole-state trial-mean NEES</h3>", wins]
    tables += [
               "<h3>Outage drift: horizontal error at 10, 30 and 60 s into each outage</h3>", outage_table_html(res)]
    body_so_far = "\n".join(head + tables + parts)
    facts = "<h2 id=\"run\">Run facts</h2>" + facts_html(res, time.monotonic() - t0)
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>insmc report: {esc(res.name)}</title><style>{CSS}</style></head><body>\n"
            + body_so_far + "\n" + facts + "\n</body></html>\n")
    path = os.path.join(res.dir, "report.html")
    write_atomic(path, page)
    return path, time.monotonic() - t0


def main(argv):
    if len(argv) != 2:
        print("usage: report.py RESULTS_DIR", file=sys.stderr)
        return 2
    try:
        path, seconds = build(argv[1])
    except report_data.ResultsError as e:
        print(f"report.py: {e}", file=sys.stderr)
        return 2
    except (KeyError, IndexError, TypeError, ValueError) as e:
        # summary.json or a CSV without the shape this report reads (another insmc version?).
        if os.environ.get("INSMC_REPORT_TRACEBACK"):
            raise
        print(f"report.py: {os.path.abspath(argv[1])}: the result files do not have the shape of an insmc run "
              f"({type(e).__name__}: {e})", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - one message, never a traceback
        if os.environ.get("INSMC_REPORT_TRACEBACK"):
            raise
        print(f"report.py: {os.path.abspath(argv[1])}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    print(f"report: {path} ({seconds:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
