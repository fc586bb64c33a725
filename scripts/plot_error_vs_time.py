#!/usr/bin/env python3
"""Plots the error-against-run-time study of bitmask visibility sampling.

Reads the CSV of bench/visibility_accuracy (one row per scene, sample count
and method) and writes an SVG with one panel per scene: run time (ms, log
scale) against the mismatch rate with the exact answer (log scale), one
curve per sample count through the Hough table resolutions, and the exact
method (mismatch 0 by definition) as hollow markers on a strip below the
log axis. Plain Python (no matplotlib: CI has python3 and numpy only).

usage: plot_error_vs_time.py CSV SVG [--title TEXT]
"""
import argparse
import csv
import math
import sys
from collections import OrderedDict

COLORS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666"]
PANEL_W, PANEL_H = 400, 330
PLOT_L, PLOT_R, PLOT_T, PLOT_B = 62, 14, 30, 78  # margins inside a panel
STRIP_H = 22  # the "exact (0 mismatches)" strip under the log axis


def read_rows(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.append({
                "scene": r["scene"],
                "triangles": int(r["triangles"]),
                "samples": int(r["samples"]),
                "method": r["method"],
                "table": int(r["hough_res"]),
                "ms": float(r["ms_median"]),
                "rate": float(r["mismatch_rate"]),
                "res": int(r["res"]),
            })
    if not rows:
        sys.exit(f"error: {path}: no rows")
    return rows


def decade_range(values, pad=1.0):
    """Whole decades around the values; `pad` > 1 leaves room right of the largest."""
    lo, hi = min(values), max(values) * pad
    a, b = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    return a, max(b, a + 1)


def fmt_ms(v):
    return f"{v:g}" if v < 1e4 else f"1e{int(round(math.log10(v)))}"


def esc(s):
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def panel(out, x0, y0, scene, rows, sample_colors):
    w, h = PANEL_W - PLOT_L - PLOT_R, PANEL_H - PLOT_T - PLOT_B
    px, py = x0 + PLOT_L, y0 + PLOT_T  # top-left of the log plot area
    times = [r["ms"] for r in rows]
    rates = [r["rate"] for r in rows if r["method"] == "hough" and r["rate"] > 0]
    xa, xb = decade_range(times, pad=1.8)  # room for the table labels
    ya, yb = decade_range(rates) if rates else (-6, -1)

    def X(ms):
        return px + (math.log10(ms) - xa) / (xb - xa) * w

    def Y(rate):
        return py + h - (math.log10(rate) - ya) / (yb - ya) * h

    strip_y = py + h + 8 + STRIP_H / 2
    out.append(f'<text x="{x0 + PANEL_W / 2}" y="{y0 + 18}" text-anchor="middle" font-weight="bold">'
               f'{esc(scene)} ({rows[0]["triangles"]:,} triangles, receiver {rows[0]["res"]}&#178;)</text>')
    out.append(f'<rect x="{px}" y="{py}" width="{w}" height="{h}" fill="none" stroke="#000"/>')
    out.append(f'<rect x="{px}" y="{py + h + 8}" width="{w}" height="{STRIP_H}" fill="#f4f4f4" stroke="#999"/>')
    out.append(f'<text x="{px - 4}" y="{strip_y + 4}" text-anchor="end" font-size="10">0 (exact)</text>')
    # Ticks: decades labelled, 2 and 5 as minor ticks.
    for d in range(xa, xb + 1):
        for m in (1, 2, 5):
            v = m * 10.0 ** d
            if d == xb and m > 1:
                continue
            x = X(v)
            major = m == 1
            out.append(f'<line x1="{x:.1f}" y1="{py}" x2="{x:.1f}" y2="{py + h + 8 + STRIP_H}" '
                       f'stroke="{"#ccc" if major else "#eee"}"/>')
            if major or (xb - xa) <= 2:
                out.append(f'<text x="{x:.1f}" y="{py + h + 8 + STRIP_H + 14}" text-anchor="middle" '
                           f'font-size="10">{fmt_ms(v)}</text>')
    for d in range(ya, yb + 1):
        y = Y(10.0 ** d)
        out.append(f'<line x1="{px}" y1="{y:.1f}" x2="{px + w}" y2="{y:.1f}" stroke="#ccc"/>')
        out.append(f'<text x="{px - 4}" y="{y + 4:.1f}" text-anchor="end" font-size="10">1e{d}</text>')
        for m in (2, 5):
            if d < yb:
                ym = Y(m * 10.0 ** d)
                out.append(f'<line x1="{px}" y1="{ym:.1f}" x2="{px + 5}" y2="{ym:.1f}" stroke="#000"/>')
    out.append(f'<text x="{px + w / 2}" y="{y0 + PANEL_H - 12}" text-anchor="middle" font-size="11">'
               f'time (ms, median)</text>')
    out.append(f'<text transform="translate({x0 + 14},{py + h / 2}) rotate(-90)" text-anchor="middle" '
               f'font-size="11">mismatch rate vs exact</text>')
    # One curve per sample count through the Hough tables, in table order.
    by_samples = OrderedDict()
    for r in sorted(rows, key=lambda r: (r["samples"], r["table"])):
        by_samples.setdefault(r["samples"], []).append(r)
    largest = max(by_samples)
    for n, series in by_samples.items():
        color = sample_colors[n]
        hough = [r for r in series if r["method"] == "hough"]
        pts = [(X(r["ms"]), Y(r["rate"]) if r["rate"] > 0 else strip_y, r) for r in hough]
        on_axis = [(x, y) for x, y, r in pts if r["rate"] > 0]
        if len(on_axis) > 1:
            path = " ".join(f"{x:.1f},{y:.1f}" for x, y in on_axis)
            out.append(f'<polyline points="{path}" fill="none" stroke="{color}" stroke-width="1.5"/>')
        for x, y, r in pts:
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3" fill="{color}"/>')
            if n == largest:
                out.append(f'<text x="{x + 4:.1f}" y="{y - 5:.1f}" font-size="9" fill="{color}">'
                           f'{r["table"]}&#178;</text>')
        for r in series:
            if r["method"] == "exact":
                out.append(f'<rect x="{X(r["ms"]) - 4:.1f}" y="{strip_y - 4:.1f}" width="8" height="8" '
                           f'fill="#fff" stroke="{color}" stroke-width="1.5"/>')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("svg")
    ap.add_argument("--title", default="Bitmask visibility sampling: Hough lookup error against run time")
    args = ap.parse_args()
    rows = read_rows(args.csv)
    scenes = OrderedDict()
    for r in rows:
        scenes.setdefault(r["scene"], []).append(r)
    sample_counts = sorted({r["samples"] for r in rows})
    sample_colors = {n: COLORS[i % len(COLORS)] for i, n in enumerate(sample_counts)}
    cols = min(len(scenes), 3)
    nrows = (len(scenes) + cols - 1) // cols
    legend_h = 58
    width, height = cols * PANEL_W, 34 + nrows * PANEL_H + legend_h
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="#fff"/>',
           f'<text x="{width / 2}" y="20" text-anchor="middle" font-size="14">{esc(args.title)}</text>']
    for k, (scene, srows) in enumerate(scenes.items()):
        panel(out, (k % cols) * PANEL_W, 34 + (k // cols) * PANEL_H, scene, srows, sample_colors)
    # Legend: colours are sample counts; dots Hough tables (labelled on the
    # largest count), hollow squares the exact method.
    ly = 34 + nrows * PANEL_H + 14
    x = 20
    for n in sample_counts:
        c = sample_colors[n]
        out.append(f'<line x1="{x}" y1="{ly}" x2="{x + 22}" y2="{ly}" stroke="{c}" stroke-width="1.5"/>')
        out.append(f'<circle cx="{x + 11}" cy="{ly}" r="3" fill="{c}"/>')
        out.append(f'<text x="{x + 28}" y="{ly + 4}">{n} samples</text>')
        x += 125
    out.append(f'<text x="20" y="{ly + 24}" font-size="11">dots: Hough lookup, table 64&#178; to 1024&#178; '
               f'(labelled on the largest sample count); hollow squares: exact method (0 mismatches by '
               f'definition), on the strip under each panel</text>')
    out.append(f'<text x="20" y="{ly + 40}" font-size="11">mismatch rate = bits differing from the exact '
               f'answer / (sample, texel) pairs; time = median of repetitions</text>')
    out.append("</svg>")
    with open(args.svg, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
