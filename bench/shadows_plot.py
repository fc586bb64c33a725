#!/usr/bin/python3
"""Error against time of `viscell shadows` (issue 20) from shadows_bench --csv:
one panel per scene, mean |V_ours - V_embree| over the hit pixels against
ours' time, one line per sample count through the lut's table sizes, the
exact method as a square and Embree's time as a dashed line of the same colour.

Usage: /usr/bin/python3 bench/shadows_plot.py CSV OUT.svg (Debian's python3: matplotlib)
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 4.2), squeeze=False)
    colours = {}
    for ax, scene in zip(axes[0], scenes):
        by_n = defaultdict(list)
        for r in rows:
            if r["scene"] == scene:
                by_n[int(r["samples"])].append(r)
        for k, (n, rs) in enumerate(sorted(by_n.items())):
            c = colours.setdefault(n, f"C{k}")
            lut = sorted((r for r in rs if r["method"] == "lut"), key=lambda r: int(r["lut_res"]))
            floor = 1e-6  # the exact method's error is Embree's (about 1e-5 of the pairs): drawn at least here
            ax.plot([float(r["ms"]) for r in lut], [max(float(r["mean_err"]), floor) for r in lut], "o-", color=c,
                    label=f"N={n} lut")
            for r in lut:
                ax.annotate(f"{r['lut_res']}³", (float(r["ms"]), max(float(r["mean_err"]), floor)), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
            for r in rs:
                if r["method"] == "exact":
                    ax.plot([float(r["ms"])], [max(float(r["mean_err"]), floor)], "s", color=c, markersize=8,
                            markerfacecolor="none", label=f"N={n} exact")
            ax.axvline(float(rs[0]["embree_ms"]), color=c, linestyle="--", linewidth=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time (ms; dashed: Embree shadow rays)")
        ax.set_ylabel("mean |V - V_embree|")
        tris = rows[[r["scene"] for r in rows].index(scene)]["triangles"]
        ax.set_title(f"{scene} ({tris} triangles, {rows[0]['res']}²)")
        ax.grid(True, which="both", linewidth=0.3)
    axes[0][-1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
