#!/usr/bin/python3
"""Billboard clouds against simplification at equal output size (issue 16).

Per scene and Θ: `viscell bbc` (view-dependent, textured) gives N output triangles (a quad counts as two)
and its texture memory; `viscell simplify --method vd` runs at the same Θ (its own size), and qem, openmesh
and meshopt run at N triangles. Every output is then measured by the same independent evaluation,
`viscell simplify --evaluate ORIG OUT` (libcheck/simplify_check: sampled viewpoints of the viewcell × original
surface points and their closest points on the output); for bbc the error of its own mapping (the projection
it proves, the command's max_error_deg) is given beside it. Writes docs/bbc_vs_simplify.csv and prints the
Markdown table that docs/ACCURACY.md quotes.

  /usr/bin/python3 scripts/bbc_vs_simplify.py [--quick]
  VISCELL=/tmp/viscell_copy CITY_BENCH=build/bench/billboard_cloud_bench /usr/bin/python3 scripts/bbc_vs_simplify.py
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
V = os.environ.get("VISCELL", os.path.join(ROOT, "build", "viscell"))
BENCH = os.environ.get("CITY_BENCH", os.path.join(ROOT, "build", "bench", "billboard_cloud_bench"))
DATA = os.path.join(ROOT, "..", "shared", "data")
DOCS = os.path.join(ROOT, "docs")
SAMPLES = "4000"


def viscell(args):
    r = subprocess.run([V] + args + ["--json", "--quiet"], capture_output=True, text=True)
    if not r.stdout.strip():
        raise RuntimeError(" ".join(args) + ": " + r.stderr)
    return json.loads(r.stdout)


def halfspace_one_diagonal_away(mesh):
    """The half-space x <= xmin - diagonal (the CLI tests' viewcell)."""
    b = viscell(["info", mesh])["bbox"]
    lo, hi = b["min"], b["max"]
    diag = math.dist(lo, hi)
    return ["--halfspace", repr(lo[0] - diag), "0", "0", "-1", "0", "0"]


def evaluate(orig, out, cell):
    t = viscell(["simplify", "--evaluate", orig, out, "--samples", SAMPLES] + cell)
    return t["measured_error_deg"]


def main():
    quick = "--quick" in sys.argv
    tmp = tempfile.mkdtemp()
    city = os.path.join(tmp, "city.obj")
    subprocess.run([BENCH, "--write-city", "20", "21", city], check=True, capture_output=True)
    scenes = [("smallpine", os.path.join(DATA, "scenes/smallpine/scene.gltf"), None, [0.5] if quick else [0.25, 0.5]),
              ("balloon", os.path.join(DATA, "scenes/balloon/scene.gltf"), None, [0.5]),
              ("city 20x21", city, ["--halfspace", "0", "-10", "0", "0", "-1", "0"], [0.1] if quick else [0.1, 0.5])]
    rows = []
    for name, mesh, cell, thetas in scenes:
        cell = cell or halfspace_one_diagonal_away(mesh)
        for theta in thetas:
            out = os.path.join(tmp, "bbc_%s_%g.obj" % (name.split()[0], theta))
            b = viscell(["bbc", mesh, "--theta-deg", str(theta), "--samples", SAMPLES, "--out", out] + cell)
            a = b["assets"][0]
            n = a["triangles_out"]
            rows.append(dict(scene=name, theta=theta, method="bbc vd", triangles_in=a["triangles_in"], triangles_out=n,
                             texture_bytes=a["output_size"]["texture_bytes_rgba8"], own_error=a["max_error_deg"],
                             closest_error=evaluate(mesh, out, cell), time_ms=a["time_ms"],
                             total_ms=b["timings_ms"]["total"]))
            out_e = os.path.join(tmp, "bbce_%s_%g.obj" % (name.split()[0], theta))
            e = viscell(["bbc", mesh, "--epsilon", "0.01", "--samples", SAMPLES, "--out", out_e] + cell)
            ea = e["assets"][0]
            rows.append(dict(scene=name, theta=theta, method="bbc eps 0.01", triangles_in=ea["triangles_in"],
                             triangles_out=ea["triangles_out"], texture_bytes=ea["output_size"]["texture_bytes_rgba8"],
                             own_error=ea["max_error_deg"], closest_error=evaluate(mesh, out_e, cell),
                             time_ms=ea["time_ms"], total_ms=e["timings_ms"]["total"]))
            for m in ["vd", "qem", "openmesh", "meshopt"]:
                o = os.path.join(tmp, "%s_%s_%g.obj" % (m, name.split()[0], theta))
                size = ["--theta-deg", str(theta)] if m == "vd" else ["--target-triangles", str(n)]
                s = viscell(["simplify", mesh, "--method", m, "--out", o, "--samples", SAMPLES] + size + cell)
                sa = s["assets"][0]
                if "error" in sa:
                    rows.append(dict(scene=name, theta=theta, method=m, triangles_in=a["triangles_in"],
                                     triangles_out=None, texture_bytes=0, own_error=None, closest_error=None,
                                     time_ms=None, total_ms=None, note=sa["error"]))
                    continue
                rows.append(dict(scene=name, theta=theta, method="simplify " + m, triangles_in=sa["triangles_in"],
                                 triangles_out=sa["triangles_out"], texture_bytes=0,
                                 own_error=sa["measured_error_deg"] if m == "vd" else None,
                                 closest_error=evaluate(mesh, o, cell), time_ms=sa["time_ms"],
                                 total_ms=s["timings_ms"]["total"]))
            print(name, theta, "done", file=sys.stderr)
    keys = ["scene", "theta", "method", "triangles_in", "triangles_out", "texture_bytes", "own_error",
            "closest_error", "time_ms", "total_ms"]
    os.makedirs(DOCS, exist_ok=True)
    with open(os.path.join(DOCS, "bbc_vs_simplify.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in rows:
            w.writerow([r.get(k) for k in keys])

    def fmt(x, d=3):
        return "-" if x is None else ("%.*g" % (d, x))

    md = ["| scene | Θ° | method | triangles | texture (RGBA8) | own mapping° | closest point° | ms | command ms |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tex = "-" if not r["texture_bytes"] else "%.2f MiB" % (r["texture_bytes"] / 2 ** 20)
        tri = "-" if r["triangles_out"] is None else "%d → %d" % (r["triangles_in"], r["triangles_out"])
        md.append("| %s | %g | %s | %s | %s | %s | %s | %s | %s |" % (
            r["scene"], r["theta"], r["method"], tri, tex, fmt(r["own_error"]), fmt(r["closest_error"]),
            fmt(r["time_ms"], 4), fmt(r["total_ms"], 4)))
    print("\n".join(md))


if __name__ == "__main__":
    main()
