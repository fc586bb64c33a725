#!/usr/bin/env python3
"""bench/repair_peers: `viscell repair` (its default, and its CGAL alpha wrap,
`--fallback alpha-wrap`) against MeshFix (pymeshfix from PyPI) on the real
broken meshes of ../shared/data, in one run.

Both outputs are judged by the same verification: the peer's output goes
through `viscell repair OUT X --fallback off`, which returns a mesh that needs
no step unchanged and verifies it in full (closed, manifold, outward,
intersection-free, three-axis voxels, TetGen); the peer passes when that
leaves its mesh unchanged and every check passes. Times: ours is the JSON
`timings_ms.repair` (reading excluded), MeshFix's the `MeshFix.repair()` call.

"area kept": the area of the input's triangles whose three corner positions
are, bit for bit, those of an output triangle (orientation ignored), over
the input's area; computed here, in numpy, for every tool from the OFF
files (ours also reports it in its JSON: the two must agree, which the
script checks). pymeshfix returns positions rounded to about six
significant digits (horse: every vertex 1.9e-6 to 2.0e-6 of the diagonal
from the input's), so MeshFix's last column also counts a corner within
1e-5 of the diagonal of an input vertex as that vertex.

pymeshfix lives in a benchmark-only virtual environment this script creates
(build/venv-bench, with Debian's numpy through --system-site-packages); the
product never depends on it.

Usage: /usr/bin/python3 bench/repair_peers.py [--viscell build/viscell] [MESH ...]
       (MESH relative to ../shared/data; default: the set of bench/repair)
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "build", "venv-bench")
PEER = "pymeshfix==0.18.1"
DEFAULT = ["broken/bunny-pymeshfix.ply", "broken/bunny-trimesh.ply", "broken/chair_model.obj",
           "broken/cycloidal.ply", "broken/ogre.obj", "broken/lato000.ply", "broken/conrod.stl",
           "broken/cat_01.stl", "broken/heart.stl", "broken/mech-holes-shark.off", "broken/blobby-shuffled.off",
           "scans/stanford-bunny.obj", "scans/horse.ply", "scans/dragon_vrip_res4.ply", "scenes/office_chair.obj",
           "cad/gears.stl", "cad/spot.obj"]


def in_venv():
    return os.path.realpath(sys.prefix) == os.path.realpath(VENV)


def ensure_venv():
    """Creates the venv with the peer once, then re-runs this script inside it."""
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", VENV], check=True)
    if subprocess.run([py, "-c", "import pymeshfix"], capture_output=True).returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "-q", PEER], check=True)
    os.execv(py, [py] + sys.argv)


def read_off(path):
    """Positions and triangles of viscell's OFF output (one vertex or face
    per line; attributes such as STOFF's uv after the position are skipped)."""
    import numpy as np
    with open(path) as fh:
        lines = [l for l in fh.read().splitlines() if l.strip() and not l.startswith("#")]
    if not lines[0].endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    nv, nf = (int(x) for x in lines[1].split()[:2])
    v = np.array([[float(x) for x in l.split()[:3]] for l in lines[2:2 + nv]], dtype=np.float64)
    f = []
    for l in lines[2 + nv:2 + nv + nf]:
        w = l.split()
        n = int(w[0])
        idx = [int(x) for x in w[1:1 + n]]
        f.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, n - 1))
    return v, np.array(f, dtype=np.int64).reshape(-1, 3)


def write_off(path, v, f):
    with open(path, "w") as out:
        out.write(f"OFF\n{len(v)} {len(f)} 0\n")
        for p in v:
            out.write(f"{p[0]!r} {p[1]!r} {p[2]!r}\n")
        for t in f:
            out.write(f"3 {t[0]} {t[1]} {t[2]}\n")


def viscell_json(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    try:
        return r.returncode, json.loads(r.stdout)
    except json.JSONDecodeError:
        return r.returncode, {"error": r.stderr.strip().splitlines()[-1:] or ["no output"]}


def triangle_areas(v, f):
    """The area of each triangle f of positions v."""
    import numpy as np

    a = v[f]
    return 0.5 * np.linalg.norm(np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]), axis=1)


def area_kept(v_in, f_in, v_out, f_out):
    """Input area kept (see the module doc): each triangle as its three
    corners sorted lexicographically, matched exactly."""
    import numpy as np

    def keys(v, f):
        c = v[f]  # (T, 3 corners, 3 coordinates)
        order = np.lexsort((c[:, :, 2], c[:, :, 1], c[:, :, 0]), axis=1)
        c = np.take_along_axis(c, order[:, :, None], axis=1)
        return np.ascontiguousarray(c.reshape(len(f), 9)).view(np.dtype((np.void, 72))).ravel()

    if len(f_in) == 0:
        return float("nan")
    area = triangle_areas(v_in, f_in)
    if len(f_out) == 0:
        return 0.0
    found = np.isin(keys(v_in, f_in), keys(v_out, f_out))
    return float(area[found].sum() / area.sum()) if area.sum() > 0 else 1.0


def area_kept_near(v_in, f_in, v_out, f_out, tol):
    """As area_kept, but an output corner within `tol` of an input vertex
    counts as that vertex (pymeshfix rounds the positions it returns): the
    output's corners snapped to the nearest input vertex (scipy KD-tree),
    triangles matched by their vertex ids."""
    import numpy as np
    from scipy.spatial import cKDTree

    if len(f_in) == 0:
        return float("nan")
    area = triangle_areas(v_in, f_in)
    if len(f_out) == 0:
        return 0.0
    uniq, inv = np.unique(v_in, axis=0, return_inverse=True)
    ids_in = np.sort(inv.reshape(-1)[f_in], axis=1)
    d, near = cKDTree(uniq).query(v_out)
    near = np.where(d <= tol, near, -1 - np.arange(len(v_out)))  # far corners match nothing
    ids_out = np.sort(near[f_out], axis=1)
    key = lambda x: np.ascontiguousarray(x.astype(np.int64)).view(np.dtype((np.void, 24))).ravel()
    found = np.isin(key(ids_in), key(ids_out))
    return float(area[found].sum() / area.sum()) if area.sum() > 0 else 1.0


def run_ours(a, src, base, extra):
    """viscell repair SRC -> base.off with `extra` options: (passed, seconds, fallback, T out, area kept, JSON's
    area kept)."""
    rc, js = viscell_json([a.viscell, "repair", src, base + ".off", "--json"] + extra)
    ok = rc == 0 and js.get("checks", {}).get("passed", False)
    secs = js.get("timings_ms", {}).get("repair", float("nan")) / 1000
    return ok, secs, js.get("fallback_used", "-"), js.get("change", {}).get("triangles", 0), \
        js.get("change", {}).get("input_area_kept", float("nan")), rc


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--viscell", default=os.path.join(ROOT, "build", "viscell"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    ap.add_argument("meshes", nargs="*", default=DEFAULT)
    a = ap.parse_args()
    import numpy as np
    import pymeshfix

    tmp = tempfile.mkdtemp(prefix="repair-peers-")
    print(f"load average at the start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("| mesh | T in | ours: fallback | ours: T out | ours: verified | ours s | ours: area kept | "
          "alpha wrap: T out | alpha wrap: verified | alpha wrap s | alpha wrap: area kept | "
          "MeshFix: T out | MeshFix: verified | MeshFix s | MeshFix: area kept | MeshFix: area kept, 1e-5 diag |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    ok = {"ours": 0, "wrap": 0, "meshfix": 0}
    secs = {"ours": [], "wrap": [], "meshfix": []}
    kept = {"ours": [], "wrap": [], "meshfix": []}
    mismatches = []
    for rel in a.meshes:
        src = os.path.join(a.data, rel)
        base = os.path.join(tmp, rel.replace("/", "_"))
        # The input's triangles as viscell reads them (OFF: every input format).
        subprocess.run([a.viscell, "convert", src, base + ".in.off", "-q"], check=True)
        v_in, f_in = read_off(base + ".in.off")
        row = {}
        for tool, extra in (("ours", []), ("wrap", ["--fallback", "alpha-wrap"])):
            o_ok, o_s, fb, t_out, js_kept, rc = run_ours(a, src, base + "." + tool, extra)
            k = float("nan")
            if os.path.exists(base + "." + tool + ".off"):
                v_o, f_o = read_off(base + "." + tool + ".off")
                k = area_kept(v_in, f_in, v_o, f_o)
                if not abs(k - js_kept) <= 1e-9:
                    mismatches.append(f"{rel} {tool}: numpy {k} vs JSON {js_kept}")
            row[tool] = (fb, t_out, o_ok, o_s, k)
        # MeshFix on the same triangles, welded at exactly equal positions, as
        # trimesh loads it (OBJ and glTF split vertices at UV seams; MeshFix
        # would see the seams as holes): welding moves no position.
        v, inv = np.unique(v_in, axis=0, return_inverse=True)
        f = inv.reshape(-1)[f_in]
        t0 = time.perf_counter()
        mf = pymeshfix.MeshFix(v, f)
        mf.repair()
        p_s = time.perf_counter() - t0
        pv, pf = np.asarray(mf.points, dtype=np.float64), np.asarray(mf.faces, dtype=np.int64).reshape(-1, 3)
        p_ok = False
        if len(pf):
            write_off(base + ".meshfix.off", pv, pf)
            prc, chk = viscell_json([a.viscell, "repair", base + ".meshfix.off", base + ".meshfix.check.off",
                                     "--fallback", "off", "--json"])
            p_ok = prc == 0 and chk.get("unchanged", False) and chk.get("checks", {}).get("passed", False)
        row["meshfix"] = ("-", len(pf), p_ok, p_s, area_kept(v_in, f_in, pv, pf))
        diag = float(np.linalg.norm(v_in.max(axis=0) - v_in.min(axis=0)))
        near = area_kept_near(v_in, f_in, pv, pf, 1e-5 * diag)
        for tool in row:
            ok[tool] += row[tool][2]
            secs[tool].append(row[tool][3])
            kept[tool].append(row[tool][4])

        def cells(tool, fallback=False):
            fb, t_out, t_ok, t_s, k = row[tool]
            return ([fb] if fallback else []) + [str(t_out), "yes" if t_ok else "no", f"{t_s:.2f}", f"{k:.4f}"]

        print("| " + " | ".join([rel, str(len(f_in))] + cells("ours", True) + cells("wrap") + cells("meshfix") +
                                [f"{near:.4f}"]) + " |", flush=True)
    n = len(a.meshes)
    print(f"\nverified: ours {ok['ours']} / {n}, alpha wrap {ok['wrap']} / {n}, MeshFix {ok['meshfix']} / {n}")
    for tool, name in (("ours", "ours"), ("wrap", "alpha wrap"), ("meshfix", "MeshFix")):
        print(f"{name}: median {statistics.median(secs[tool]):.2f} s, worst {max(secs[tool]):.2f} s, "
              f"median area kept {statistics.median(kept[tool]):.4f}")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if mismatches:
        print("area kept: numpy and viscell's JSON disagree on:\n  " + "\n  ".join(mismatches))
    else:
        print("area kept: numpy and viscell's JSON agree on every output (1e-9)")


if __name__ == "__main__":
    if not in_venv():
        ensure_venv()
    main()
