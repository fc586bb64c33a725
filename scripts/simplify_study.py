#!/usr/bin/python3
"""Simplification study: vd against qem, openmesh and meshopt at equal triangle
count, each output measured by the same independent evaluation
(`viscell simplify`'s measured_error_deg). Writes docs/simplify_study.md (the
tables docs/ACCURACY.md and docs/BENCHMARKS.md quote), docs/simplify_study.csv
and docs/simplify_error_vs_triangles.svg.

  /usr/bin/python3 scripts/simplify_study.py [--quick]   # runs everything (~15 min on 2 cores)
  /usr/bin/python3 scripts/simplify_study.py --plot-only # the SVG again from the CSV
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
V = os.environ.get("VISCELL", os.path.join(ROOT, "build", "viscell"))  # a copy, to keep building meanwhile
DATA = os.path.join(ROOT, "..", "shared", "data")
DOCS = os.path.join(ROOT, "docs")


def city(path, n=10):
    """About 4,000 triangles of boxes on a grid (the thesis' city-like test): 2 per face, bases open."""
    import random
    rnd = random.Random(1)
    v, f = [], []
    for i in range(n):
        for j in range(n):
            x0, y0 = i * 3.0, j * 3.0
            h = rnd.uniform(1, 8)
            # Each building: 4 walls subdivided in 4 rows + a roof, so some collapses are possible.
            rows = 4
            base = len(v)
            corners = [(x0, y0), (x0 + 2, y0), (x0 + 2, y0 + 2), (x0, y0 + 2)]
            for r in range(rows + 1):
                for (cx, cy) in corners:
                    v.append((cx, cy, h * r / rows))
            for r in range(rows):
                for k in range(4):
                    a = base + r * 4 + k
                    b = base + r * 4 + (k + 1) % 4
                    c, d = a + 4, b + 4
                    f += [(a, b, d), (a, d, c)]
            top = base + rows * 4
            f += [(top, top + 1, top + 2), (top, top + 2, top + 3)]
    with open(path, "w") as out:
        for p in v:
            out.write("v %g %g %g\n" % p)
        for t in f:
            out.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
    return len(f)


OUT_DIR = tempfile.mkdtemp()  # the simplified meshes themselves are not kept


def run(args):
    r = subprocess.run([V, "simplify"] + args + ["--out-dir", OUT_DIR, "--json", "--quiet"],
                       capture_output=True, text=True)
    if not r.stdout.strip():
        raise RuntimeError(r.stderr)
    a = json.loads(r.stdout)["assets"][0]
    if "error" in a:
        raise RuntimeError(" ".join(args) + ": " + a["error"])
    return a


def main():
    quick = "--quick" in sys.argv
    tmp = tempfile.mkdtemp()
    city_path = os.path.join(tmp, "city.obj")
    city(city_path)
    box = os.path.join(tmp, "box.obj")
    with open(box, "w") as out:
        out.write("v -0.5 -0.5 -4\nv 0.5 -0.5 -4\nv 0.5 0.5 -4\nv -0.5 0.5 -4\n"
                  "v -0.5 -0.5 -3\nv 0.5 -0.5 -3\nv 0.5 0.5 -3\nv -0.5 0.5 -3\n"
                  "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
                  "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n")
    # Meshes in the unit-ish range of spot/gears; the half-space is far below, the box close in front.
    meshes = [("spot", os.path.join(DATA, "cad/spot.obj")), ("gears", os.path.join(DATA, "cad/gears.stl"))]
    cells = [("half-space z<-20", ["--halfspace", "0", "0", "-20", "0", "0", "-1"]),
             ("box 3 units away", ["--viewcell", box])]
    thetas = [0.5] if quick else [0.1, 0.5]
    rows = []
    for mname, mpath in meshes:
        for cname, cargs in cells:
            for theta in thetas:
                vd = run([mpath, "--method", "vd", "--theta-deg", str(theta), "--samples", "5000"] + cargs)
                n = vd["triangles_out"]
                rows.append((mname, cname, theta, "vd", vd))
                for m in ["qem", "openmesh", "meshopt"]:
                    r = run([mpath, "--method", m, "--target-triangles", str(n), "--samples", "5000"] + cargs)
                    rows.append((mname, cname, theta, m, r))
                print(mname, cname, theta, "done", file=sys.stderr)
    # The city: half-space viewcell at the bottom, 0.1°.
    city_rows = []
    vd = run([city_path, "--method", "vd", "--theta-deg", "0.1", "--samples", "5000",
              "--halfspace", "15", "-5", "0", "0", "-1", "0"])
    city_rows.append(("vd", vd))
    for m in ["qem", "openmesh", "meshopt"]:
        city_rows.append((m, run([city_path, "--method", m, "--target-triangles", str(vd["triangles_out"]),
                                  "--samples", "5000", "--halfspace", "15", "-5", "0", "0", "-1", "0"])))
    # Throughput at ratio 0.1 on the dragon (no evaluation).
    # The readers take no .gz (yet): decompress the dragon first.
    dragon_gz = os.path.join(DATA, "scans/dragon_vrip.ply.gz")
    dragon = os.path.join(tmp, "dragon_vrip.ply")
    thr = []
    if not quick and os.path.exists(dragon_gz):
        import gzip
        import shutil
        with gzip.open(dragon_gz, "rb") as src, open(dragon, "wb") as dst:
            shutil.copyfileobj(src, dst)
        for m in ["qem", "openmesh", "meshopt"]:
            r = run([dragon, "--method", m, "--ratio", "0.1", "--samples", "0"])
            thr.append((m, r))
        # vd with a half-space 1 below the dragon (5 of its sizes), Θ = 0.5°: ~3 min, ~7 GB (the mapping).
        r = run([dragon, "--method", "vd", "--ratio", "0.1", "--samples", "0", "--theta-deg", "0.5",
                 "--halfspace", "0", "-1", "0", "0", "-1", "0"])
        thr.append(("vd (half-space y<-1, Θ 0.5°)", r))
        # The same with the bound function (a displacement bound per triangle, no pieces): seconds, ~0.3 GB.
        r = run([dragon, "--method", "vd", "--function", "bound", "--ratio", "0.1", "--samples", "0",
                 "--theta-deg", "0.5", "--halfspace", "0", "-1", "0", "0", "-1", "0"])
        thr.append(("vd --function bound (half-space y<-1, Θ 0.5°)", r))

    def fmt(x, d=4):
        return "-" if x is None else ("%.*g" % (d, x))

    os.makedirs(DOCS, exist_ok=True)
    with open(os.path.join(DOCS, "simplify_study.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mesh", "viewcell", "theta_deg", "method", "triangles_in", "triangles_out", "proven_error_deg",
                    "measured_error_deg", "measured_error_closest_deg", "time_ms"])
        for mname, cname, theta, m, r in rows:
            w.writerow([mname, cname, theta, m, r["triangles_in"], r["triangles_out"], r["proven_error_deg"],
                        r["measured_error_deg"], r.get("measured_error_closest_deg"), r["time_ms"]])
    md = ["# Simplification study (generated by scripts/simplify_study.py)", "",
          "Each row: the vd output at Θ, then the baselines at vd's triangle count. `measured` is the independent",
          "evaluation (vd: its own simplification function at every piece corner and centroid; the others: closest",
          "points, the mapping most favourable to them), `closest` the closest-point figure for vd too.", "",
          "| mesh | viewcell | Θ° | method | triangles | proven° | measured° | closest° | ms |",
          "|---|---|---|---|---|---|---|---|---|"]
    for mname, cname, theta, m, r in rows:
        md.append("| %s | %s | %g | %s | %d → %d | %s | %s | %s | %.0f |" % (
            mname, cname, theta, m, r["triangles_in"], r["triangles_out"], fmt(r["proven_error_deg"]),
            fmt(r["measured_error_deg"]), fmt(r.get("measured_error_closest_deg")), r["time_ms"]))
    md += ["", "City-like scene (%d triangles, 100 boxes), half-space viewcell at the side, Θ = 0.1°:" %
           city_rows[0][1]["triangles_in"], "",
           "| method | triangles out | proven° | measured° | ms |", "|---|---|---|---|---|"]
    for m, r in city_rows:
        md.append("| %s | %d | %s | %s | %.0f |" % (m, r["triangles_out"], fmt(r["proven_error_deg"]),
                                                   fmt(r["measured_error_deg"]), r["time_ms"]))
    if thr:
        md += ["", "Throughput, dragon (%d triangles) at ratio 0.1:" % thr[0][1]["triangles_in"], "",
               "| method | triangles out | proven° | ms | input triangles/s |", "|---|---|---|---|---|"]
        for m, r in thr:
            md.append("| %s | %d | %s | %.0f | %.3g |" % (m, r["triangles_out"], fmt(r["proven_error_deg"]),
                                                         r["time_ms"], r["triangles_in"] / (r["time_ms"] / 1000)))
    with open(os.path.join(DOCS, "simplify_study.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    plot_svg(os.path.join(DOCS, "simplify_study.csv"), os.path.join(DOCS, "simplify_error_vs_triangles.svg"))
    print("\n".join(md))


def plot_svg(csv_path, svg_path):
    """Measured error against triangles out, log-log, one colour per method (plain SVG, no matplotlib)."""
    import math
    rows = list(csv.DictReader(open(csv_path, newline="")))
    colors = {"vd": "#1f77b4", "qem": "#ff7f0e", "openmesh": "#2ca02c", "meshopt": "#d62728"}
    pts = [(float(r["triangles_out"]), float(r["measured_error_deg"]), r) for r in rows
           if r["measured_error_deg"] not in ("", "None")]
    W, H, L, R, T, B = 640, 420, 70, 150, 40, 50
    xs = [math.log10(p[0]) for p in pts]
    ys = [math.log10(p[1]) for p in pts]
    x0, x1 = math.floor(min(xs) * 4) / 4, math.ceil(max(xs) * 4) / 4
    y0, y1 = math.floor(min(ys)), math.ceil(max(ys))
    sx = lambda v: L + (math.log10(v) - x0) / (x1 - x0) * (W - L - R)
    sy = lambda v: H - B - (math.log10(v) - y0) / (y1 - y0) * (H - T - B)
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
           'font-size="12">' % (W, H), '<rect width="%d" height="%d" fill="#fff"/>' % (W, H),
           '<text x="%d" y="22" text-anchor="middle" font-size="14">spot and gears: measured error from the '
           'viewcell at equal triangle count</text>' % (W / 2)]
    out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>' % (L, T, W - L - R, H - T - B))
    for e in range(int(y0), int(y1) + 1):
        v = 10.0 ** e
        out.append('<line x1="%d" x2="%d" y1="%.1f" y2="%.1f" stroke="#ddd"/>' % (L, W - R, sy(v), sy(v)))
        out.append('<text x="%d" y="%.1f" text-anchor="end">%g°</text>' % (L - 6, sy(v) + 4, v))
    for v in [500, 700, 1000, 1500, 2000, 3000, 5000]:
        if x0 <= math.log10(v) <= x1:
            out.append('<text x="%.1f" y="%d" text-anchor="middle">%d</text>' % (sx(v), H - B + 16, v))
    out.append('<text x="%d" y="%d" text-anchor="middle">triangles out (log)</text>' % ((L + W - R) / 2, H - 12))
    for n, e, r in pts:
        c = colors.get(r["method"], "#666")
        if r["viewcell"].startswith("half"):
            out.append('<circle cx="%.1f" cy="%.1f" r="4" fill="%s"/>' % (sx(n), sy(e), c))
        else:
            out.append('<rect x="%.1f" y="%.1f" width="8" height="8" fill="none" stroke="%s" stroke-width="1.5"/>'
                       % (sx(n) - 4, sy(e) - 4, c))
    y = T + 10
    for m, c in colors.items():
        out.append('<circle cx="%d" cy="%d" r="4" fill="%s"/><text x="%d" y="%d">%s</text>'
                   % (W - R + 16, y, c, W - R + 26, y + 4, m))
        y += 18
    out.append('<text x="%d" y="%d" font-size="11">dots: half-space</text>' % (W - R + 12, y + 8))
    out.append('<text x="%d" y="%d" font-size="11">squares: box</text>' % (W - R + 12, y + 24))
    out.append("</svg>")
    with open(svg_path, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    if "--plot-only" in sys.argv:
        plot_svg(os.path.join(DOCS, "simplify_study.csv"), os.path.join(DOCS, "simplify_error_vs_triangles.svg"))
    else:
        main()
