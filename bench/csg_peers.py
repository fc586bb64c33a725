#!/usr/bin/env python3
"""bench/csg_peers: `viscell csg` (solid slicemaps) against Manifold
(manifold3d from PyPI, exact-topology mesh Booleans) on the intersection of
two real closed meshes, in one run, with CGAL's exact corefinement volume
(`viscell csg --reference`) as the truth for both.

Times: ours is the JSON `timings_ms.total` of `viscell csg` minus its
reading, reference and hashing stages (the two voxelizations, the combine
and the count); Manifold's is the Boolean and its volume (meshes built
before the clock starts). Medians of --reps runs.

manifold3d lives in the benchmark-only virtual environment build/venv-bench
(made here if missing, with Debian's numpy); the product never depends on it.

Usage: /usr/bin/python3 bench/csg_peers.py [--viscell build/viscell] [--reps 3]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "build", "venv-bench")
PEERS = ["manifold3d==4.0.0", "trimesh"]
DATA = os.path.join(ROOT, "..", "shared", "data")
A, B = os.path.join(DATA, "cad", "spot.obj"), os.path.join(DATA, "scans", "bunny-closed.off")


def ensure_venv():
    if os.path.realpath(sys.prefix) == os.path.realpath(VENV):
        return
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", VENV], check=True)
    if subprocess.run([py, "-c", "import manifold3d, trimesh"], capture_output=True).returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "-q"] + PEERS, check=True)
    os.execv(py, [py] + sys.argv)


def viscell_json(cmd):
    r = subprocess.run(cmd + ["--json"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr}")
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--viscell", default=os.path.join(ROOT, "build", "viscell"))
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    ensure_venv()
    import manifold3d
    import numpy as np
    import trimesh

    ref = viscell_json([args.viscell, "csg", A, B, "--op", "intersection", "--res", "32", "--reference"])
    exact = ref["reference"]["exact_volume"]
    cgal_ms = ref["timings_ms"]["reference"]

    def manifold_of(path):
        m = trimesh.load(path, force="mesh", process=False)
        m.merge_vertices(merge_tex=True, merge_norm=True)  # one vertex per position (OBJ seams split them)
        return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(m.vertices, dtype=np.float32),
                                                   tri_verts=np.asarray(m.faces, dtype=np.uint32)))

    ma, mb = manifold_of(A), manifold_of(B)
    times, vol = [], 0.0
    for _ in range(args.reps):
        t = time.perf_counter()
        vol = (ma ^ mb).volume()
        times.append((time.perf_counter() - t) * 1e3)
    man_ms = statistics.median(times)
    print(f"spot ∩ bunny-closed: exact volume {exact:.9g} (CGAL Epeck corefinement, {cgal_ms:.0f} ms)\n")
    print("| method | time ms (median) | volume | relative error | time / Manifold |")
    print("|---|---|---|---|---|")
    from importlib.metadata import version
    print(f"| Manifold {version('manifold3d')} (float32 mesh) "
          f"| {man_ms:.1f} | {vol:.6f} | {(vol - exact) / exact:.2e} | 1 |")
    for res in (64, 128, 256, 512):
        ts, v = [], 0.0
        for _ in range(args.reps):
            r = viscell_json([args.viscell, "csg", A, B, "--op", "intersection", "--res", str(res)])
            tm = r["timings_ms"]
            ts.append(tm["total"] - tm.get("read", 0) - tm.get("hash", 0))
            v = r["volume"]
        ms = statistics.median(ts)
        print(f"| viscell csg {res}³ | {ms:.1f} | {v:.6f} | {(v - exact) / exact:.2e} | {ms / man_ms:.2f} |")


if __name__ == "__main__":
    main()
