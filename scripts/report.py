#!/usr/bin/python3
"""Summary and HTML report of a viscell pipeline run.

Reads every step envelope under OUT (OUT/<asset>/<step>/<variant>.json, as
pipelines/viscell_step.py writes them) and writes into --out-dir:

  summary.csv   one row per asset, step and variant: status, times, the
                step's key results, its error measure, the error line
  summary.md    counts, the failures with their error lines, the table
  report.html   self-contained (images inline): the failures, the per-asset
                table, error-against-run-time plots (log-log, one curve per
                method through its knob, one panel per asset) wherever the
                reports carry an error and a time, and the pictures the
                steps made (voxel grid slices, shadow maps, penumbra drawings)

The page counts its own images once loaded (body data-images, data-broken-
images, data-plots), so a headless browser can check that it renders.
Needs numpy and matplotlib (Debian's python3-numpy, python3-matplotlib).
Exit status 0; 3 with --strict when a step failed; 2 when OUT holds no
envelope.

usage: report.py OUT [--out-dir DIR] [--max-images N] [--strict]
"""
import argparse
import base64
import csv
import html
import io
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STEP_ORDER = ["info", "repair", "voxelize", "check_voxelize", "visibility", "penumbra", "simplify", "evaluate"]
COLORS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666"]


def natural_key(text):
    """res64 before res128."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", text)]


def find_envelopes(out, skip_dir):
    envs = []
    for folder, dirs, names in os.walk(out):
        dirs[:] = sorted(d for d in dirs
                         if os.path.abspath(os.path.join(folder, d)) != skip_dir and not d.startswith("."))
        if os.path.basename(folder) not in STEP_ORDER:
            continue
        for n in sorted(names):
            if not n.endswith(".json"):
                continue
            path = os.path.join(folder, n)
            try:
                with open(path) as f:
                    env = json.load(f)
            except (OSError, json.JSONDecodeError) as e:
                print(f"report: skipping {path}: {e}", file=sys.stderr)
                continue
            if isinstance(env, dict) and {"asset", "step", "variant", "status"} <= env.keys():
                env["_path"] = path
                envs.append(env)
    envs.sort(key=lambda e: (e["asset"], STEP_ORDER.index(e["step"]), natural_key(e["variant"])))
    return envs


def fmt(v):
    if isinstance(v, float):
        if v == 0:
            return "0"
        return f"{v:.4g}"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return str(v)


def first_asset_row(report):
    # `simplify` reports one row per input asset; a pipeline job has one.
    rows = (report or {}).get("assets") or []
    return rows[0] if rows else {}


def key_results(env):
    """[(label, value)]: what a reader looks at first, per step."""
    r = env.get("report") or {}
    if env["status"] == "skipped":
        return []
    s = env["step"]
    if s == "info":
        return [("triangles", r.get("triangles")), ("closed", r.get("closed")), ("components", r.get("components")),
                ("boundary edges", r.get("boundary_edges")), ("non-manifold edges", r.get("non_manifold_edges"))]
    if s == "repair":
        ch, ck = r.get("change") or {}, r.get("checks") or {}
        return [("written", r.get("written")), ("fallback", r.get("fallback_used")),
                ("triangles", f"{(r.get('before') or {}).get('triangles')} → {ch.get('triangles')}"),
                ("hausdorff", ch.get("hausdorff")), ("failed checks", ", ".join(ck.get("failed") or []) or "none")]
    if s == "voxelize":
        return [("res", "×".join(map(str, (r.get("grid") or {}).get("res") or []))), ("mode", r.get("mode")),
                ("set voxels", r.get("set_voxels"))]
    if s == "check_voxelize":
        return [("disagreements", r.get("disagreements")), ("ours wrong", (r.get("classes") or {}).get("ours_wrong")),
                ("voxels", r.get("voxels"))]
    if s == "simplify":
        a = first_asset_row(r)
        return [("method", r.get("method")), ("triangles", f"{a.get('triangles_in')} → {a.get('triangles_out')}"),
                ("measured °", a.get("measured_error_deg")), ("proven °", a.get("proven_error_deg"))]
    if s == "evaluate":
        return [("measured °", r.get("measured_error_deg")), ("triangles", r.get("triangles_out"))]
    if s == "visibility":
        return [("hidden fraction", r.get("hidden_fraction")), ("method", r.get("method")),
                ("samples", r.get("num_samples"))]
    if s == "penumbra":
        return [("regions", r.get("region_count")), ("unbounded", r.get("unbounded_regions")),
                ("total area", r.get("total_area")), ("bound", r.get("bound")), ("light", r.get("light"))]
    return []


def by_key(envs):
    return {(e["asset"], e["step"], e["variant"]): e for e in envs}


def error_points(envs):
    """{measure: [(asset, series, knob, time_ms, error)]} for the plots.

    check_voxelize: the fraction of voxels that differ from Embree against the
      voxelization time (transform + bin + raster, no I/O) of the voxelize step
      it checks (series: mode and
      rules, knob: the variant, usually the resolution);
    evaluate (or simplify's own evaluation): the measured angular error against
      the simplification time (series: method);
    visibility: the mismatch rate of a hough variant's hidden samples with an
      exact variant of the same asset, against the sampling time;
    repair: the two-sided Hausdorff distance against the repair time."""
    idx = by_key(envs)
    pts = {}
    for e in envs:
        if e["status"] != "ok":
            continue
        r, s = e["report"] or {}, e["step"]
        if s == "check_voxelize":
            vox = idx.get((e["asset"], "voxelize", e["variant"]))
            vr = (vox or {}).get("report") or {}
            tm = vr.get("timings_ms") or {}
            if "raster" not in tm or not r.get("voxels"):
                continue
            t = sum(tm.get(k, 0.0) for k in ("transform", "bin", "raster"))  # the voxelization, not the I/O
            if not r.get("voxels"):
                continue
            series = f"{r.get('mode')}, {r.get('rules')} rules"
            pts.setdefault("voxelize: fraction of voxels differing from Embree", []).append(
                (e["asset"], series, e["variant"], t, r["disagreements"] / r["voxels"]))
        elif s in ("evaluate", "simplify"):
            simp = e if s == "simplify" else idx.get((e["asset"], "simplify", e["variant"]))
            a = first_asset_row((simp or {}).get("report"))
            err = r.get("measured_error_deg") if s == "evaluate" else a.get("measured_error_deg")
            if s == "simplify" and (e["asset"], "evaluate", e["variant"]) in idx:
                continue  # the evaluate step's measurement is the one plotted
            if err is None or a.get("time_ms") is None:
                continue
            series = ((simp or {}).get("report") or {}).get("method") or "?"
            pts.setdefault("simplify: measured angular error (degrees)", []).append(
                (e["asset"], series, e["variant"], a["time_ms"], err))
        elif s == "visibility" and r.get("method") != "exact":
            ref = exact_visibility_of(envs, e)
            t = (r.get("timings_ms") or {}).get("visibility")
            if ref is None or t is None:
                continue
            rate = hidden_mismatch_rate(e, ref)
            if rate is not None:
                pts.setdefault("visibility: mismatch rate of the hidden samples with the exact method", []).append(
                    (e["asset"], r.get("method"), e["variant"], t, rate))
        elif s == "repair" and r.get("written"):
            h = (r.get("change") or {}).get("hausdorff")
            t = (r.get("timings_ms") or {}).get("repair")
            if h is not None and t is not None:
                pts.setdefault("repair: Hausdorff distance to the input", []).append(
                    (e["asset"], r.get("fallback_used") or "none", e["variant"], t, h))
    return pts


def exact_visibility_of(envs, e):
    """The exact variant of the same asset, receiver map and samples, if the run has one."""
    r = e["report"] or {}
    for o in envs:
        ro = o.get("report") or {}
        if (o["asset"] == e["asset"] and o["step"] == "visibility" and o["status"] == "ok"
                and ro.get("method") == "exact" and ro.get("receiver_res") == r.get("receiver_res")
                and ro.get("num_samples") == r.get("num_samples")):
            return o
    return None


def hidden_mismatch_rate(e, ref):
    """Differing hidden-sample bits / (texels x samples), from the two --out-hidden
    maps (uint64, H x W x words; bits past the sample count are 0 in both)."""
    a, b = (e.get("files") or {}).get("hidden"), (ref.get("files") or {}).get("hidden")
    if not a or not b or not os.path.exists(a) or not os.path.exists(b):
        return None
    x, y = np.load(a, mmap_mode="r"), np.load(b, mmap_mode="r")
    if x.shape != y.shape:
        return None
    diff = np.bitwise_xor(np.asarray(x), np.asarray(y)).view(np.uint8)
    n = (e["report"] or {}).get("num_samples") or 64 * x.shape[2]
    return int(np.unpackbits(diff).sum()) / (x.shape[0] * x.shape[1] * n)


def png_data_uri(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=96, bbox_inches="tight")
    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def plot_measure(title, points):
    """One panel per asset; per series a line through its variants (natural order).
    Zero errors sit on a floor line (hollow markers): log axes have no 0."""
    assets = sorted({p[0] for p in points})
    cols = min(3, len(assets))
    rows = math.ceil(len(assets) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    positive = [p[4] for p in points if p[4] > 0]
    floor = min(positive) / 10 if positive else 1e-9
    series_all = sorted({p[1] for p in points})
    for ax, asset in zip(axes.flat, assets):
        for si, series in enumerate(series_all):
            sp = sorted((p for p in points if p[0] == asset and p[1] == series), key=lambda p: natural_key(p[2]))
            if not sp:
                continue
            xs = [max(p[3], 1e-3) for p in sp]
            ys = [p[4] if p[4] > 0 else floor for p in sp]
            color = COLORS[si % len(COLORS)]
            ax.plot(xs, ys, "-", color=color, lw=1.2, label=series)
            for x, y, p in zip(xs, ys, sp):
                ax.plot([x], [y], "o", color=color, mfc=color if p[4] > 0 else "white", ms=5)
                ax.annotate(p[2], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
        if not positive or any(p[4] == 0 for p in points if p[0] == asset):
            ax.axhline(floor, color="#999", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ys_here = [p[4] if p[4] > 0 else floor for p in points if p[0] == asset]
        if ys_here and min(ys_here) == max(ys_here):
            ax.set_ylim(min(ys_here) / 3, max(ys_here) * 3)
        ax.set_title(asset, fontsize=9)
        ax.set_xlabel("time (ms)", fontsize=8)
        ax.set_ylabel("error", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(assets):]:
        ax.axis("off")
    fig.suptitle(title + ("  (hollow: 0, drawn on the dotted floor)" if any(p[4] == 0 for p in points) else ""),
                 fontsize=10)
    return png_data_uri(fig)


def load_grid(path, report):
    """The voxel grid of a voxelize step as a boolean (NX, NY, NZ) view; the
    file is memory-mapped, so only the slices drawn are read."""
    a = np.load(path, mmap_mode="r")
    nz = ((report.get("grid") or {}).get("res") or [0, 0, 0])[2]
    packed = bool((report.get("params") or {}).get("npy-packed"))
    return a, packed, nz


def grid_slices_png(path, report, title):
    a, packed, nz = load_grid(path, report)
    nx, ny = a.shape[0], a.shape[1]
    if packed:
        def zslice(k):
            return (np.asarray(a[:, :, k // 8]) >> (k % 8)) & 1
        def xslice(i):
            return np.unpackbits(np.asarray(a[i]), axis=1, bitorder="little")[:, :nz]
        def yslice(j):
            return np.unpackbits(np.asarray(a[:, j]), axis=1, bitorder="little")[:, :nz]
    else:
        nz = a.shape[2]
        def zslice(k):
            return np.asarray(a[:, :, k])
        def xslice(i):
            return np.asarray(a[i])
        def yslice(j):
            return np.asarray(a[:, j])
    fig, axes = plt.subplots(1, 3, figsize=(9, 3.2))
    for ax, img, label in ((axes[0], xslice(nx // 2).T, f"x = {nx // 2} (y →, z ↑)"),
                           (axes[1], yslice(ny // 2).T, f"y = {ny // 2} (x →, z ↑)"),
                           (axes[2], zslice(nz // 2).T, f"z = {nz // 2} (x →, y ↑)")):
        ax.imshow(img, origin="lower", cmap="Greys", interpolation="nearest", vmin=0, vmax=1)
        ax.set_title(label, fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=9)
    return png_data_uri(fig)


def file_data_uri(path):
    mime = {".png": "image/png", ".svg": "image/svg+xml"}[os.path.splitext(path)[1]]
    with open(path, "rb") as f:
        return f"data:{mime};base64," + base64.b64encode(f.read()).decode()


def pictures(envs, max_images):
    """[(title, data URI)] of what the steps drew, and how many were left out."""
    out, left = [], 0
    for e in envs:
        if e["status"] != "ok":
            continue
        for role, path in sorted((e.get("files") or {}).items()):
            if not os.path.exists(path):
                continue
            title = f"{e['asset']} · {e['step']} {e['variant']} · {role}"
            ext = os.path.splitext(path)[1]
            if role == "grid" and ext == ".npy":
                make = lambda p=path, r=e["report"], t=title: grid_slices_png(p, r or {}, t)
            elif ext in (".png", ".svg"):
                make = lambda p=path: file_data_uri(p)
            else:
                continue
            if len(out) >= max_images:
                left += 1
                continue
            try:
                out.append((title, make()))
            except (OSError, ValueError) as err:
                print(f"report: cannot draw {path}: {err}", file=sys.stderr)
    return out, left


def step_time_ms(e):
    t = ((e.get("report") or {}).get("timings_ms") or {}).get("total")
    return t if t is not None else e.get("wall_ms")


def error_measure(e, points):
    for measure, pts in points.items():
        for p in pts:
            if p[0] == e["asset"] and p[2] == e["variant"] and measure.startswith(
                    {"check_voxelize": "voxelize", "evaluate": "simplify", "simplify": "simplify",
                     "repair": "repair", "visibility": "visibility"}.get(e["step"], "-")):
                return measure.split(": ", 1)[1], p[4]
    return "", ""


def write_csv(path, envs, points):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["asset", "step", "variant", "status", "exit_code", "time_ms", "wall_ms", "error_measure",
                    "error", "results", "error_line", "envelope"])
        for e in envs:
            measure, value = error_measure(e, points)
            results = "; ".join(f"{k}={fmt(v)}" for k, v in key_results(e) if v is not None)
            t = step_time_ms(e)
            w.writerow([e["asset"], e["step"], e["variant"], e["status"], e.get("exit_code"),
                        "" if t is None else f"{t:.3f}", "" if e.get("wall_ms") is None else f"{e['wall_ms']:.3f}",
                        measure, value, results, e.get("error") or "", e["_path"]])


def counts(envs):
    c = {}
    for e in envs:
        c.setdefault(e["step"], {}).setdefault(e["status"], 0)
        c[e["step"]][e["status"]] += 1
    return c


def write_md(path, envs, out):
    c = counts(envs)
    lines = [f"# Pipeline summary: {out}", "",
             f"{len({e['asset'] for e in envs})} assets, {len(envs)} steps run.", "",
             "| step | ok | failed | skipped |", "| --- | --- | --- | --- |"]
    for s in STEP_ORDER:
        if s in c:
            lines.append(f"| {s} | {c[s].get('ok', 0)} | {c[s].get('failed', 0)} | {c[s].get('skipped', 0)} |")
    fails = [e for e in envs if e["status"] == "failed"]
    lines += ["", "## Failures", ""]
    lines += [f"- `{e['asset']}` {e['step']} {e['variant']} (exit {e.get('exit_code')}): {e.get('error')}"
              for e in fails] or ["none"]
    lines += ["", "## Steps", "", "| asset | step | variant | status | time (ms) | results |",
              "| --- | --- | --- | --- | --- | --- |"]
    for e in envs:
        t = step_time_ms(e)
        res = "; ".join(f"{k} {fmt(v)}" for k, v in key_results(e) if v is not None) or (e.get("error") or "")
        lines.append(f"| {e['asset']} | {e['step']} | {e['variant']} | {e['status']} | "
                     f"{'' if t is None else f'{t:.1f}'} | {res} |")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


PAGE_CSS = """
body{font-family:sans-serif;margin:24px;color:#222;max-width:1400px}
table{border-collapse:collapse;font-size:13px;margin:8px 0 20px}
td,th{border:1px solid #ccc;padding:3px 7px;vertical-align:top;text-align:left}
th{background:#f2f2f2} .ok{color:#1a7f37} .failed{color:#b42318;font-weight:bold} .skipped{color:#888}
.err{font-family:monospace;font-size:12px;color:#b42318} figure{display:inline-block;margin:6px;vertical-align:top}
figcaption{font-size:12px;color:#444;max-width:600px}
img.pic{max-width:600px;min-width:256px;border:1px solid #ddd;image-rendering:pixelated}
img.plot{max-width:100%} small{color:#666}
"""

SELF_CHECK = """
window.addEventListener('load', function () {
  var imgs = document.images, broken = 0;
  for (var i = 0; i < imgs.length; i++) if (!imgs[i].complete || imgs[i].naturalWidth === 0) broken++;
  document.body.dataset.images = imgs.length;
  document.body.dataset.brokenImages = broken;
  document.body.dataset.plots = document.querySelectorAll('img.plot').length;
});
"""


def write_html(path, envs, points, pics, left_out, out):
    e_ = html.escape
    c = counts(envs)
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>viscell pipeline report</title>",
             f"<style>{PAGE_CSS}</style><script>{SELF_CHECK}</script></head><body>",
             f"<h1>viscell pipeline report</h1><p><small>{e_(os.path.abspath(out))}</small></p>",
             "<table><tr><th>step</th><th>ok</th><th>failed</th><th>skipped</th></tr>"]
    for s in STEP_ORDER:
        if s in c:
            parts.append(f"<tr><td>{s}</td><td>{c[s].get('ok', 0)}</td><td>{c[s].get('failed', 0)}</td>"
                         f"<td>{c[s].get('skipped', 0)}</td></tr>")
    parts.append("</table><h2>Failures</h2>")
    fails = [e for e in envs if e["status"] == "failed"]
    if fails:
        parts.append("<table><tr><th>asset</th><th>step</th><th>variant</th><th>exit</th><th>error</th></tr>")
        for e in fails:
            parts.append(f"<tr><td>{e_(e['asset'])}</td><td>{e['step']}</td><td>{e_(e['variant'])}</td>"
                         f"<td>{e.get('exit_code')}</td><td class='err'>{e_(e.get('error') or '')}</td></tr>")
        parts.append("</table>")
    else:
        parts.append("<p>none</p>")

    parts.append("<h2>Assets</h2><table><tr><th>asset</th><th>step</th><th>variant</th><th>status</th>"
                 "<th>time (ms)</th><th>results</th></tr>")
    for e in envs:
        t = step_time_ms(e)
        res = "<br>".join(f"{e_(k)}: {e_(fmt(v))}" for k, v in key_results(e) if v is not None)
        if e["status"] != "ok":
            res = f"<span class='err'>{e_(e.get('error') or '')}</span>"
        parts.append(f"<tr><td>{e_(e['asset'])}</td><td>{e['step']}</td><td>{e_(e['variant'])}</td>"
                     f"<td class='{e['status']}'>{e['status']}</td><td>{'' if t is None else f'{t:.1f}'}</td>"
                     f"<td>{res}</td></tr>")
    parts.append("</table><h2>Error against run time</h2>")
    shown = {m: p for m, p in points.items() if any(x[4] > 0 for x in p)}
    for measure in sorted(set(points) - set(shown)):
        parts.append(f"<p>{e_(measure)}: 0 on every asset and variant (no plot).</p>")
    if shown:
        for measure, pts in shown.items():
            parts.append(f"<figure><img class='plot' alt='{e_(measure)}' src='{plot_measure(measure, pts)}'>"
                         f"<figcaption>{e_(measure)} (log-log; one curve per series through its variants)"
                         "</figcaption></figure>")
    elif not points:
        parts.append("<p>No step of this run reports an error and a time.</p>")
    parts.append("<h2>Pictures</h2>")
    for title, uri in pics:
        parts.append(f"<figure><img class='pic' alt='{e_(title)}' src='{uri}'><figcaption>{e_(title)}"
                     "</figcaption></figure>")
    if not pics:
        parts.append("<p>No step of this run drew a picture.</p>")
    if left_out:
        parts.append(f"<p><small>{left_out} more pictures left out (--max-images).</small></p>")
    parts.append("</body></html>\n")
    with open(path, "w") as f:
        f.write("\n".join(parts))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", help="the pipeline's output folder")
    ap.add_argument("--out-dir", help="where the summary goes (default OUT/report)")
    ap.add_argument("--max-images", type=int, default=48, help="pictures in report.html (default 48)")
    ap.add_argument("--strict", action="store_true", help="exit 3 when a step failed")
    args = ap.parse_args()
    out_dir = args.out_dir or os.path.join(args.out, "report")
    envs = find_envelopes(args.out, os.path.abspath(out_dir))
    if not envs:
        print(f"report: no step envelopes under {args.out}", file=sys.stderr)
        return 2
    os.makedirs(out_dir, exist_ok=True)
    points = error_points(envs)
    pics, left = pictures(envs, args.max_images)
    write_csv(os.path.join(out_dir, "summary.csv"), envs, points)
    write_md(os.path.join(out_dir, "summary.md"), envs, args.out)
    write_html(os.path.join(out_dir, "report.html"), envs, points, pics, left, args.out)
    fails = [e for e in envs if e["status"] == "failed"]
    print(f"report: {len(envs)} steps of {len({e['asset'] for e in envs})} assets, {len(fails)} failed; "
          f"{os.path.join(out_dir, 'report.html')}")
    for e in fails:
        print(f"report: FAILED {e['asset']} {e['step']} {e['variant']}: {e.get('error')}")
    return 3 if fails and args.strict else 0


if __name__ == "__main__":
    sys.exit(main())
