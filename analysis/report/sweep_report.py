#!/usr/bin/env python3
"""Report of an `insmc sweep` run: DIR/sweep.json -> DIR/report.html (self-contained, PNGs embedded).

Two grid parameters: heatmaps over the grid of the whole-state ANEES / dof (1 for a consistent filter),
the fractions of epochs with ANEES and ANIS inside their 95 % bounds, the RMS horizontal error and the
end-of-outage drift P95 of every outage. One parameter: the same figures as line plots. More
parameters, or a list of points: line plots against the point index. The recommended point (the
consistent one with the lowest longest-outage P95, chosen by insmc) is marked with a star; points
that fail the consistency rule are marked with an x.

DIR must hold one complete sweep: sweep.json, and sweep.csv as its manifest records it
(result_files.py). report.html is written as .report.html.<16 hex>.tmp and renamed, and listed in
DIR/report_files.json first, so the next `insmc sweep` into DIR removes it.

Usage: sweep_report.py DIR
Exit status: 0 done; 2 DIR holds no complete sweep, or sweep.json is malformed or has no rows (one
message names DIR and what); 1 anything else.
"""
import base64
import html
import io
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import result_files  # noqa: E402


def _num(x):
    return float("nan") if x is None else float(x)


def metrics(sweep):
    """(title, per-row value, colormap, scale) of every figure: scale 1.0 = log centred on 1, "log" = log
    colours (a diverged point must not wash out the rest), None = linear."""
    rows = sweep["rows"]
    out = [
        ("ANEES / dof (whole state; 1 = consistent)", [_num(r["anees_mean"]) / r["state_dof"] for r in rows], "RdBu_r", 1.0),
        ("Fraction of epochs with ANEES inside the 95 % bounds", [_num(r["anees_inside_fraction"]) for r in rows], "viridis", None),
        ("Fraction of epochs with ANIS inside the 95 % bounds", [_num(r["anis_inside_fraction"]) for r in rows], "viridis", None),
        ("RMS horizontal error [m]", [_num(r["rms_h_m"]) for r in rows], "magma_r", "log"),
    ]
    n_out = max(len(r["outages"]) for r in rows)
    for w in range(n_out):
        vals = [_num(r["outages"][w]["end_p95_m"]) if w < len(r["outages"]) else float("nan") for r in rows]
        o = rows[0]["outages"][w] if w < len(rows[0]["outages"]) else {"duration_s": float("nan"), "start_s": float("nan")}
        out.append((f"Outage {w} ({o['duration_s']:g} s at {o['start_s']:g} s): drift P95 at its end [m]", vals, "magma_r", "log"))
    return out


def png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def labels(values):
    return [str(v) for v in values]


def heatmap(sweep, title, vals, cmap, centre):
    p0, p1 = sweep["parameters"][0]["key"], sweep["parameters"][1]["key"]
    rows = sweep["rows"]
    ys = list(dict.fromkeys(str(r["values"][p0]) for r in rows))
    xs = list(dict.fromkeys(str(r["values"][p1]) for r in rows))
    z = np.full((len(ys), len(xs)), np.nan)
    for r, v in zip(rows, vals):
        z[ys.index(str(r["values"][p0])), xs.index(str(r["values"][p1]))] = v
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    finite = z[np.isfinite(z)]
    if centre == "log" and finite.size and np.all(finite > 0):
        im = ax.imshow(z, cmap=cmap, origin="lower", aspect="auto", norm=matplotlib.colors.LogNorm())
        fig.colorbar(im, ax=ax)
    elif centre is not None and centre != "log" and finite.size:
        # Log colour scale centred on 1: a factor 2 too high and too low look equally wrong.
        lz = np.log10(np.where(z > 0, z, np.nan))
        span = max(1e-3, float(np.nanmax(np.abs(lz))))
        im = ax.imshow(lz, cmap=cmap, vmin=-span, vmax=span, origin="lower", aspect="auto")
        cb = fig.colorbar(im, ax=ax)
        cb.set_label("log10(ANEES / dof)")
    else:
        im = ax.imshow(z, cmap=cmap, origin="lower", aspect="auto")
        fig.colorbar(im, ax=ax)
    for i in range(len(ys)):
        for j in range(len(xs)):
            if np.isfinite(z[i, j]):
                ax.text(j, i, f"{z[i, j]:.3g}", ha="center", va="center", fontsize=8, color="black",
                        bbox=dict(facecolor="white", alpha=0.6, lw=0, pad=1))
    for k, r in enumerate(rows):
        i, j = ys.index(str(r["values"][p0])), xs.index(str(r["values"][p1]))
        if not r["consistent"]:
            ax.plot(j - 0.35, i + 0.3, "x", color="red", ms=7)
        if sweep["recommended"] is not None and sweep["recommended"]["point"] == r["point"]:
            ax.plot(j + 0.35, i + 0.3, "*", color="gold", ms=14, mec="black")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_yticks(range(len(ys)), ys)
    ax.set_xlabel(axis_label(p1))
    ax.set_ylabel(axis_label(p0))
    ax.set_title(title, fontsize=10)
    return png(fig)


def y_positive(vals):
    v = np.array(vals, dtype=float)
    return v[np.isfinite(v)] > 0


def axis_label(key):
    """A comma-separated key (several scenario paths set together) on one line per path."""
    return "\n".join(k.strip() for k in key.split(","))


def lineplot(sweep, title, vals, one_param, centre=None):
    rows = sweep["rows"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if one_param:
        p = sweep["parameters"][0]["key"]
        xs = [r["values"][p] for r in rows]
        numeric = all(isinstance(x, (int, float)) for x in xs)
        x = np.array(xs, dtype=float) if numeric else np.arange(len(rows))
        if numeric and np.all(x > 0) and x.max() / x.min() >= 20:
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(x, [str(v) for v in xs])
        ax.set_xlabel(axis_label(p))
        if numeric and np.all(y_positive(vals)) and centre == "log":
            ax.set_yscale("log")
    else:
        x = np.arange(len(rows))
        ax.set_xticks(x, [str(r["point"]) for r in rows])
        ax.set_xlabel("point (values in the table below)")
    y = np.array(vals, dtype=float)
    ax.plot(x, y, "o-")
    for xi, yi, r in zip(x, y, rows):
        if not r["consistent"]:
            ax.plot(xi, yi, "x", color="red", ms=9)
        if sweep["recommended"] is not None and sweep["recommended"]["point"] == r["point"]:
            ax.plot(xi, yi, "*", color="gold", ms=16, mec="black")
    ax.grid(True, alpha=0.3)
    ax.set_title(title, fontsize=10)
    return png(fig)


def table(sweep):
    keys = [p["key"] for p in sweep["parameters"]]
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    n_out = max(len(r["outages"]) for r in sweep["rows"])
    head += "<th>ANEES</th><th>ANEES in</th><th>ANIS</th><th>ANIS in</th><th>consistent</th><th>RMS_h [m]</th>"
    head += "".join(f"<th>outage {w} P95 [m]</th>" for w in range(n_out))
    rec = sweep["recommended"]["point"] if sweep["recommended"] is not None else None

    def f(x, d=3):
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}f}"

    body = []
    for r in sweep["rows"]:
        cells = "".join(f"<td>{html.escape(str(r['values'][k]))}</td>" for k in keys)
        cells += (f"<td>{f(r['anees_mean'], 2)}</td><td>{f(r['anees_inside_fraction'])}</td>"
                  f"<td>{f(r['anis_mean'], 2)}</td><td>{f(r['anis_inside_fraction'])}</td>"
                  f"<td>{'yes' if r['consistent'] else 'no'}</td><td>{f(r['rms_h_m'])}</td>")
        cells += "".join(f"<td>{f(o['end_p95_m'], 2)}</td>" for o in r["outages"])
        style = ' style="background:#fff3b0"' if r["point"] == rec else ""
        body.append(f"<tr{style}><td>{r['point']}</td>{cells}</tr>")
    return f"<table><tr><th>point</th>{head}</tr>{''.join(body)}</table>"


def check_shape(d, sweep):
    """The keys the page reads, each of its kind; a sweep without rows has nothing to show."""
    path = os.path.join(d, "sweep.json")
    for key, kind in (("sweep", dict), ("parameters", list), ("rows", list), ("estimator", str), ("trials", int),
                      ("seed", int), ("git_commit", str), ("consistency_rule", dict)):
        if not isinstance(sweep.get(key), kind):
            raise result_files.DirectoryError(f"{path}: key '{key}' missing or not a{'n' if kind is int else ''} "
                                              f"{kind.__name__}")
    if not sweep["rows"]:
        raise result_files.DirectoryError(f"{path}: no rows: the sweep evaluated no point; nothing to report")
    if "recommended" not in sweep:
        raise result_files.DirectoryError(f"{path}: key 'recommended' missing")


def page_html(sweep):
    params = sweep["parameters"]
    grid2 = sweep["sweep"]["kind"] == "grid" and len(params) == 2
    one = len(params) == 1
    imgs = []
    for title, vals, cmap, centre in metrics(sweep):
        b64 = heatmap(sweep, title, vals, cmap, centre) if grid2 else lineplot(sweep, title, vals, one, centre)
        imgs.append(f'<figure><img src="data:image/png;base64,{b64}" alt="{html.escape(title)}"></figure>')
    rec = sweep["recommended"]
    if rec is None:
        rec_text = "No point is consistent by the rule; no tuning is recommended."
    else:
        vals = "; ".join(f"{html.escape(k)} = {html.escape(str(v))}" for k, v in rec["values"].items())
        rec_text = (f"Point {rec['point']}: {vals}. ANEES {rec['anees_mean']:.2f} (dof {rec['state_dof']}), inside on "
                    f"{100 * rec['anees_inside_fraction']:.1f} % of epochs; ANIS {rec['anis_mean']:.2f}, inside on "
                    f"{100 * rec['anis_inside_fraction']:.1f} %; RMS horizontal {rec['rms_h_m']:.3f} m; "
                    f"longest-outage end P95 {rec['score_m']:.2f} m.")
    s = sweep["sweep"]
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Sweep {html.escape(s['name'])}</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em}}
figure{{display:inline-block;margin:0.5em}} table{{border-collapse:collapse;font-size:0.85em}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}</style></head><body>
<h1>Sweep {html.escape(s['name'])}</h1>
<p>Base scenario <code>{html.escape(s['base'])}</code>, estimator <b>{html.escape(sweep['estimator'])}</b>,
{sweep['trials']} trials per point on seed {sweep['seed']} (the same trials at every point: common random numbers).
Git commit {html.escape(sweep['git_commit'])}.</p>
<p>Consistent: {html.escape(sweep['consistency_rule']['text'])} (min_inside_fraction:
{html.escape(str(sweep['consistency_rule']['min_inside_fraction']))}). Red x: not consistent.
Gold star: recommended.</p>
<h2>Recommended tuning</h2><p>{rec_text}</p>
<h2>Figures</h2>{''.join(imgs)}
<h2>All points</h2>{table(sweep)}
</body></html>
"""
    return page


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 1
    d = os.path.abspath(argv[1])
    try:
        sweep = result_files.load_marker(d, "sweep.json", "an `insmc sweep`")
        run_id = result_files.check_manifest(d, sweep, "sweep.json")
        check_shape(d, sweep)
        page = page_html(sweep)
    except result_files.DirectoryError as e:
        print(f"sweep_report.py: {e}", file=sys.stderr)
        return 2
    except (KeyError, IndexError, TypeError, ValueError) as e:
        print(f"sweep_report.py: {d}: sweep.json does not have the shape of an insmc sweep ({type(e).__name__}: {e})",
              file=sys.stderr)
        return 2
    try:
        files = result_files.ReportFiles(d, "sweep_report.py", run_id)
        files.add("report.html")
        result_files.write_atomic(os.path.join(d, "report.html"), page)
    except OSError as e:
        print(f"sweep_report.py: {d}: cannot write report.html: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
