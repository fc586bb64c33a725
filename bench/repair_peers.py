#!/usr/bin/env python3
"""bench/repair_peers: `viscell repair` (its default) against MeshFix (pymeshfix
from PyPI) on the real broken meshes of ../shared/data, in one run.

Both outputs are judged by the same verification: the peer's output goes
through `viscell repair OUT X --fallback off`, which returns a mesh that needs
no step unchanged and verifies it in full (closed, manifold, outward,
intersection-free, three-axis voxels, TetGen); the peer passes when that
leaves its mesh unchanged and every check passes. Times: ours is the JSON
`timings_ms.repair` (reading excluded), MeshFix's the `MeshFix.repair()` call.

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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--viscell", default=os.path.join(ROOT, "build", "viscell"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    ap.add_argument("meshes", nargs="*", default=DEFAULT)
    a = ap.parse_args()
    import numpy as np
    import pymeshfix

    tmp = tempfile.mkdtemp(prefix="repair-peers-")
    print("| mesh | T in | ours: fallback | ours: T out | ours: verified | ours s | MeshFix: T out | "
          "MeshFix: verified | MeshFix s |")
    print("|---|---|---|---|---|---|---|---|---|")
    ours_ok = peer_ok = 0
    ours_t, peer_t = [], []
    for rel in a.meshes:
        src = os.path.join(a.data, rel)
        base = os.path.join(tmp, rel.replace("/", "_"))
        rc, ours = viscell_json([a.viscell, "repair", src, base + ".ours.ply", "--json"])
        o_ok = rc == 0 and ours.get("checks", {}).get("passed", False)
        o_s = ours.get("timings_ms", {}).get("repair", float("nan")) / 1000
        # MeshFix on the same triangles (OFF through viscell: every input format).
        subprocess.run([a.viscell, "convert", src, base + ".in.off", "-q"], check=True)
        v, f = read_off(base + ".in.off")
        # Welded at exactly equal positions, as trimesh loads it (OBJ and
        # glTF split vertices at UV seams; MeshFix would see the seams as holes).
        v, inv = np.unique(v, axis=0, return_inverse=True)
        f = inv.reshape(-1)[f]
        t0 = time.perf_counter()
        mf = pymeshfix.MeshFix(v, f)
        mf.repair()
        p_s = time.perf_counter() - t0
        pv, pf = mf.points, mf.faces
        p_ok = False
        if len(pf):
            write_off(base + ".meshfix.off", pv, pf)
            prc, chk = viscell_json([a.viscell, "repair", base + ".meshfix.off", base + ".meshfix.check.off",
                                     "--fallback", "off", "--json"])
            p_ok = prc == 0 and chk.get("unchanged", False) and chk.get("checks", {}).get("passed", False)
        ours_ok += o_ok
        peer_ok += p_ok
        ours_t.append(o_s)
        peer_t.append(p_s)
        print(f"| {rel} | {len(f)} | {ours.get('fallback_used', '-')} | "
              f"{ours.get('change', {}).get('triangles', '-')} | {'yes' if o_ok else 'no'} | {o_s:.2f} | "
              f"{len(pf)} | {'yes' if p_ok else 'no'} | {p_s:.3f} |", flush=True)
    n = len(a.meshes)
    print(f"\nverified: ours {ours_ok} / {n}, MeshFix {peer_ok} / {n}; median s: ours "
          f"{statistics.median(ours_t):.2f}, MeshFix {statistics.median(peer_t):.3f}")


if __name__ == "__main__":
    if not in_venv():
        ensure_venv()
    main()
