#!/usr/bin/python3
"""Error against run time of `viscell shadows --method occlusion-textures`
(issue 21, thesis ch. 11) next to the exact bitmask methods (`exact` at a few
light-sample counts N, `lut`), on three real scenes of ../shared/data, each
standing on a ground quad this script adds:

  foliage  scenes/smallpine/scene.gltf  (a pine of foliage cards, y up)
  bunnies  scans/bunny-closed.off, two copies side by side (y up)
  office   scenes/office_chair.obj (y up)

The reference of each scene is `viscell shadows --method exact --samples N`
(grid pattern; N = 1024, 256 for the bunnies, whose 150k triangles make N =
1024 take minutes) of the same view and rect light; the ground is a closed
thin slab, so closed casters keep back-face culling; `viscell check shadows` of that
configuration compares every one of its bits with Embree shadow rays (run once
per scene, its verdict goes into the CSV; --no-check skips it). Each run is
`viscell shadows ... --out F.exr --json`; its error is |V - V_ref| over the hit
pixels (mean and max), its time viscell's `timings_ms.total` minus the mesh
read and the view samples (which every method shares), and `total` itself.

Occlusion-texture runs (a subsampled grid, about 20 per scene): K = 4..64 at
R = 512; R = 128..2048 at K = 16 (SAT, probabilistic, orthographic); mipmap and
NBuffers at K = 4, 16 and R = 256, 1024; the sum and max fusions; the
perspective slicing; the projection on the successor; a distant light (sun)
against a rect light 1000 scene sizes away of the same angular size (foliage
and office).

Writes OUT/occlusion_textures_study.csv, OUT/occlusion_textures_study.md (the
Markdown table), docs/occlusion_textures_error_vs_time.svg, and the table into
docs/ACCURACY.md between the markers <!-- occlusion-textures-study:begin -->
and <!-- occlusion-textures-study:end --> (when both are there).

Usage: /usr/bin/python3 scripts/occlusion_textures_study.py [--viscell build/viscell] [--out DIR]
       [--scenes foliage,bunnies,office] [--res 256] [--no-check] [--quick] [--keep DIR]
(Debian's python3: numpy, matplotlib; --quick: a few runs per scene, for a smoke test.)
"""
import argparse
import csv
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "..", "shared", "data")


def read_exr_v(path):
    """The FLOAT channel of a one-channel scanline EXR (NONE, ZIPS or ZIP), as (H, W) float32."""
    b = open(path, "rb").read()
    if b[:4] != b"\x76\x2f\x31\x01":
        raise ValueError(f"{path}: not an EXR")
    pos, attrs = 8, {}
    while b[pos] != 0:
        end = b.index(b"\0", pos)
        name = b[pos:end].decode()
        tend = b.index(b"\0", end + 1)
        size = struct.unpack_from("<i", b, tend + 1)[0]
        attrs[name] = b[tend + 5 : tend + 5 + size]
        pos = tend + 5 + size
    pos += 1
    xmin, ymin, xmax, ymax = struct.unpack("<4i", attrs["dataWindow"])
    w, h = xmax - xmin + 1, ymax - ymin + 1
    comp = attrs["compression"][0]
    lines = {0: 1, 2: 1, 3: 16}[comp]
    chunks = (h + lines - 1) // lines
    offsets = struct.unpack_from(f"<{chunks}Q", b, pos)
    out = np.empty((h, w), np.float32)
    for off in offsets:
        y, size = struct.unpack_from("<ii", b, off)
        raw = b[off + 8 : off + 8 + size]
        n = min(lines, ymax + 1 - y) * w * 4
        if comp != 0 and size < n:
            t = np.frombuffer(zlib.decompress(raw), np.uint8).astype(np.int64)
            d = t.copy()
            d[1:] -= 128
            t = (np.cumsum(d) % 256).astype(np.uint8)  # undo the predictor
            half = (n + 1) // 2
            u = np.empty(n, np.uint8)
            u[0::2], u[1::2] = t[:half], t[half:]  # undo the interleave
            raw = u.tobytes()
        rows = np.frombuffer(raw, "<f4").reshape(-1, w)
        out[y - ymin : y - ymin + rows.shape[0]] = rows
    return out


def read_obj(path):
    vs, fs = [], []
    for line in open(path):
        if line.startswith("v "):
            vs.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(x.split("/")[0]) for x in line.split()[1:]]
            for k in range(1, len(idx) - 1):
                fs.append([idx[0], idx[k], idx[k + 1]])
    return np.array(vs), np.array(fs, np.int64) - 1


def write_obj(path, parts):
    with open(path, "w") as f:
        base = 0
        for v, t in parts:
            for p in v:
                f.write(f"v {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}\n")
            for a, b, c in t + base + 1:
                f.write(f"f {a} {b} {c}\n")
            base += len(v)


def vec(*xs):
    return [f"{x:.9g}" for x in xs]


def build_scene(name, viscell, tmp):
    """The scene file (mesh + ground), its camera, rect light, sun and up axis."""
    src, up, copies, ref_n = {
        "foliage": ("scenes/smallpine/scene.gltf", 1, 1, 1024),
        "bunnies": ("scans/bunny-closed.off", 1, 2, 256),
        "office": ("scenes/office_chair.obj", 1, 1, 1024),
    }[name]
    conv = os.path.join(tmp, name + "_in.obj")
    subprocess.run([viscell, "convert", os.path.join(DATA, src), conv, "--quiet"], check=True)
    v, t = read_obj(conv)
    h1, h2 = [k for k in range(3) if k != up]
    parts = []
    size = v.max(0) - v.min(0)
    for c in range(copies):
        off = np.zeros(3)
        off[h1] = (c - (copies - 1) / 2) * 1.15 * size[h1]
        parts.append((v + off, t))
    allv = np.vstack([p[0] for p in parts])
    lo, hi = allv.min(0), allv.max(0)
    centre = (lo + hi) / 2
    ext = max(hi[h1] - lo[h1], hi[h2] - lo[h2]) / 2
    height = hi[up] - lo[up]
    # Ground: a closed slab (a box, outward) of half-side 1.6 ext whose top is the lowest point, so that closed
    # casters keep `--backface-culling auto` on for the reference (it never changes a bit, and is far faster).
    g = np.zeros((8, 3))
    for i, (s1, s2, s3) in enumerate([(a, b, c) for c in (0, 1) for b in (-1, 1) for a in (-1, 1)]):
        g[i, h1], g[i, h2] = centre[h1] + 1.6 * s1 * ext, centre[h2] + 1.6 * s2 * ext
        g[i, up] = lo[up] - (1 - s3) * 0.02 * ext
    tri = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                    [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    vol = sum(np.dot(g[a], np.cross(g[b], g[c])) for a, b, c in tri)
    if vol < 0:
        tri = tri[:, ::-1]
    parts.append((g, tri))
    path = os.path.join(tmp, name + ".obj")
    write_obj(path, parts)
    # Rect light above, off to one side; edges along the two horizontal axes.
    ls = 0.45 * ext
    lc = centre.copy()
    lc[h1] += 0.35 * ext
    lc[h2] -= 0.25 * ext
    lc[up] = hi[up] + 0.7 * height
    corner = lc.copy()
    corner[h1] -= ls / 2
    corner[h2] -= ls / 2
    U, V = np.zeros(3), np.zeros(3)
    U[h1], V[h2] = ls, ls
    eye = centre.copy()
    eye[h1] += 1.9 * ext
    eye[h2] -= 2.6 * ext
    eye[up] = lo[up] + 1.5 * height + 0.8 * ext
    target = centre.copy()
    target[up] = lo[up] + 0.3 * height
    upv = np.zeros(3)
    upv[up] = 1
    cam = ["--eye", *vec(*eye), "--target", *vec(*target), "--up", *vec(*upv), "--fov-deg", "45"]
    rect = ["--light-rect", *vec(*corner), *vec(*U), *vec(*V)]
    # The sun: straight down, of the rect's angular size seen from the scene's centre; its reference a rect of
    # that angular size 1000 scene sizes above (the limit the sun is).
    ang = 2 * np.degrees(np.arctan(ls / 2 / np.linalg.norm(lc - centre)))
    far = 1000 * max(height, 2 * ext)
    fs = 2 * far * np.tan(np.radians(ang) / 2)
    sd = np.zeros(3)
    sd[up] = -1
    fcorner = centre.copy()
    fcorner[up] += far
    fcorner[h1] -= fs / 2
    fcorner[h2] -= fs / 2
    FU, FV = np.zeros(3), np.zeros(3)
    FU[h1], FV[h2] = fs, fs
    sun = ["--light-sun", *vec(*sd), f"{ang:.9g}"]
    far_rect = ["--light-rect", *vec(*fcorner), *vec(*FU), *vec(*FV)]
    ntri = sum(len(p[1]) for p in parts)
    return dict(name=name, path=path, cam=cam, rect=rect, sun=sun, far_rect=far_rect, triangles=ntri, ref_n=ref_n,
                light_size=ls, ext=ext, height=height)


def run(viscell, args):
    p = subprocess.run([viscell, *args, "--json"], capture_output=True, text=True)
    if p.returncode not in (0, 3):
        raise RuntimeError(f"viscell {' '.join(args)}: exit {p.returncode}\n{p.stderr}")
    return p.returncode, json.loads(p.stdout)


def method_ms(report):
    t = report["timings_ms"]
    shared = sum(v for k, v in t.items() if k.startswith("read") or k == "view_samples")
    return t["total"] - shared, t["total"]


def errors(v, ref):
    m = ~np.isnan(ref)
    if not np.array_equal(m, ~np.isnan(v)):
        raise RuntimeError("different view samples")
    d = np.abs(v[m].astype(np.float64) - ref[m])
    return float(d.mean()), float(d.max()), int(m.sum())


def configs(quick):
    ot = []
    base = dict(slices=16, res=512, filter="sat", fusion="probabilistic", projection="orthographic", succ=False)

    def add(**kw):
        c = dict(base, **kw)
        if c not in ot:
            ot.append(c)

    if quick:
        add(slices=4, res=128), add(slices=16, res=256, filter="nbuffers"), add(slices=8, res=256, filter="mipmap")
        return ot
    for k in (4, 8, 16, 32, 64):
        add(slices=k)
    for r in (128, 256, 1024, 2048):
        add(res=r)
    for f in ("mipmap", "nbuffers"):
        for k in (4, 16):
            for r in (256, 1024):
                add(slices=k, res=r, filter=f)
    for fu in ("sum", "max"):
        add(fusion=fu)
    for k in (4, 16):
        add(slices=k, projection="perspective")
    add(succ=True)
    return ot


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--viscell", default=os.path.join(ROOT, "build", "viscell"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--scenes", default="foliage,bunnies,office")
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--keep", help="keep the scene files (OBJ with the ground) and the command lines in this folder")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    started = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.scenes.split(","):
            sc = build_scene(name, a.viscell, a.keep or tmp)
            view = [sc["path"], *sc["cam"], "--res", str(a.res), str(a.res)]
            if a.keep:
                with open(os.path.join(a.keep, name + ".args"), "w") as f:
                    f.write(" ".join(view + sc["rect"]) + "\n" + " ".join(sc["sun"]) + "\n")
            ref_path = os.path.join(tmp, "ref.exr")
            ref_n = str(sc["ref_n"])
            _, rep = run(a.viscell, ["shadows", *view, *sc["rect"], "--samples", ref_n, "--pattern", "grid",
                                     "--out", ref_path])
            ref = read_exr_v(ref_path)
            ref_ms = method_ms(rep)
            check = "skipped"
            if not a.no_check:
                rc, chk = run(a.viscell, ["check", "shadows", *view, *sc["rect"], "--samples", ref_n,
                                          "--pattern", "grid"])
                check = "pass" if rc == 0 else "FAIL"
                print(f"{name}: check shadows (N {ref_n}) exit {rc}", flush=True)
            common = dict(scene=name, triangles=sc["triangles"], ref_samples=sc["ref_n"], check=check)
            print(f"{name}: {sc['triangles']} triangles, reference {ref_ms[0]:.0f} ms", flush=True)
            out = os.path.join(tmp, "run.exr")
            # The exact bitmask methods at fewer samples (their sampling error against the reference), and lut.
            for method, n, extra in [("exact", 16, []), ("exact", 64, []), ("exact", 256, []), ("lut", 256, []),
                                     ("lut", 1024, [])]:
                if (a.quick and n > 64) or (method == "exact" and n >= sc["ref_n"]) or n > sc["ref_n"]:
                    continue
                _, rep = run(a.viscell, ["shadows", *view, *sc["rect"], "--samples", str(n), "--method", method,
                                         *extra, "--out", out])
                mean, mx, hits = errors(read_exr_v(out), ref)
                ms, total = method_ms(rep)
                rows.append(dict(common, method=method, light="rect", samples=n, slices="", tex_res="",
                                 filter="", fusion="", projection="", successor="", mean_err=mean, max_err=mx,
                                 ms=ms, total_ms=total, pixels=hits))
                print(f"  {method} N {n}: mean {mean:.5f} max {mx:.4f} {ms:.0f} ms", flush=True)
            for c in configs(a.quick):
                args = ["shadows", *view, *sc["rect"], "--method", "occlusion-textures", "--slices",
                        str(c["slices"]), "--tex-res", str(c["res"]), "--filter", c["filter"], "--fusion",
                        c["fusion"], "--projection", c["projection"], "--out", out]
                if c["succ"]:
                    args.append("--project-successor")
                _, rep = run(a.viscell, args)
                mean, mx, hits = errors(read_exr_v(out), ref)
                ms, total = method_ms(rep)
                rows.append(dict(common, method="occlusion-textures", light="rect", samples="",
                                 slices=c["slices"], tex_res=c["res"], filter=c["filter"], fusion=c["fusion"],
                                 projection=c["projection"], successor=int(c["succ"]), mean_err=mean,
                                 max_err=mx, ms=ms, total_ms=total, pixels=hits))
                print(f"  OT K {c['slices']} R {c['res']} {c['filter']} {c['fusion']} {c['projection']}"
                      f"{' succ' if c['succ'] else ''}: mean {mean:.5f} max {mx:.4f} {ms:.0f} ms", flush=True)
            # The sun against its far-rect reference (not on the bunnies: one more exact run of minutes).
            if name == "bunnies":
                continue
            sref = os.path.join(tmp, "sref.exr")
            run(a.viscell, ["shadows", *view, *sc["far_rect"], "--samples", ref_n, "--pattern", "grid",
                            "--out", sref])
            sref_v = read_exr_v(sref)
            _, rep = run(a.viscell, ["shadows", *view, *sc["sun"], "--method", "occlusion-textures", "--out", out])
            mean, mx, hits = errors(read_exr_v(out), sref_v)
            ms, total = method_ms(rep)
            rows.append(dict(common, check="", method="occlusion-textures", light="sun", samples="", slices=16,
                             tex_res=256, filter="sat", fusion="probabilistic", projection="orthographic",
                             successor=0, mean_err=mean, max_err=mx, ms=ms, total_ms=total, pixels=hits))
            print(f"  sun K 16 R 256: mean {mean:.5f} max {mx:.4f} {ms:.0f} ms", flush=True)
    keys = list(rows[0].keys())
    with open(os.path.join(a.out, "occlusion_textures_study.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        w.writerows(rows)
    table = markdown(rows)
    open(os.path.join(a.out, "occlusion_textures_study.md"), "w").write(table)
    plot(rows, os.path.join(a.out, "occlusion_textures_error_vs_time.svg"))
    acc = os.path.join(ROOT, "docs", "ACCURACY.md")
    text = open(acc).read()
    b, e = "<!-- occlusion-textures-study:begin -->", "<!-- occlusion-textures-study:end -->"
    if a.out == os.path.join(ROOT, "docs") and b in text and e in text:
        i, j = text.index(b) + len(b), text.index(e)
        open(acc, "w").write(text[:i] + "\n" + table + text[j:])
    print(f"{len(rows)} runs in {time.time() - started:.0f} s; wrote {a.out}", flush=True)


def label(r):
    if r["method"] != "occlusion-textures":
        return f"{r['method']} N={r['samples']}"
    s = f"OT K={r['slices']} R={r['tex_res']} {r['filter']}"
    if r["fusion"] != "probabilistic":
        s += f" {r['fusion']}"
    if r["projection"] != "orthographic":
        s += " persp"
    if r["successor"] == 1:
        s += " succ"
    if r["light"] == "sun":
        s += " (sun)"
    return s


def markdown(rows):
    out = ["| scene | method | ms (method) | ms (total) | mean \\|ΔV\\| | max \\|ΔV\\| |", "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        out.append(f"| {r['scene']} | {label(r)} | {r['ms']:.0f} | {r['total_ms']:.0f} | {r['mean_err']:.5f} | "
                   f"{r['max_err']:.4f} |")
    checks = {r["scene"]: r["check"] for r in rows if r["check"]}
    out.append("")
    refs = {r["scene"]: r["ref_samples"] for r in rows}
    out.append("References: `--method exact` with N = " + ", ".join(f"{k} {v}" for k, v in refs.items()) +
               " grid samples; `check shadows` of each against Embree: " +
               ", ".join(f"{k} {v}" for k, v in checks.items()) + ".")
    return "\n".join(out) + "\n"


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.5 * len(scenes), 4.6), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        rs = [r for r in rows if r["scene"] == scene and r["light"] == "rect"]

        def series(pred, key):
            pts = sorted((r for r in rs if pred(r)), key=lambda r: r[key])
            return [r["ms"] for r in pts], [r["mean_err"] for r in pts]

        base = dict(filter="sat", fusion="probabilistic", projection="orthographic", successor=0)
        is_base = lambda r: r["method"] == "occlusion-textures" and all(r[k] == v for k, v in base.items())
        x, y = series(lambda r: is_base(r) and r["tex_res"] == 512, "slices")
        ax.plot(x, y, "o-", color="C0", label="OT sat, K 4..64 (R 512)")
        x, y = series(lambda r: is_base(r) and r["slices"] == 16, "tex_res")
        ax.plot(x, y, "s--", color="C1", label="OT sat, R 128..2048 (K 16)")
        for f, c, m in (("nbuffers", "C2", "^"), ("mipmap", "C3", "v")):
            pts = [r for r in rs if r["filter"] == f]
            ax.plot([r["ms"] for r in pts], [r["mean_err"] for r in pts], m, color=c, label=f"OT {f} (K 4, 16; R 256, 1024)")
        for fu, m in (("sum", "P"), ("max", "X")):
            pts = [r for r in rs if r["fusion"] == fu]
            ax.plot([r["ms"] for r in pts], [r["mean_err"] for r in pts], m, color="C4", ms=9, label=f"OT fusion {fu}")
        pts = [r for r in rs if r["projection"] == "perspective"]
        ax.plot([r["ms"] for r in pts], [r["mean_err"] for r in pts], "D", color="C5", label="OT perspective (K 4, 16)")
        pts = [r for r in rs if r["successor"] == 1]
        ax.plot([r["ms"] for r in pts], [r["mean_err"] for r in pts], "*", color="C6", ms=10, label="OT + successor")
        for meth, c in (("exact", "k"), ("lut", "C7")):
            x, y = series(lambda r: r["method"] == meth, "samples")
            ax.plot(x, y, "o:", color=c, mfc="none", label=f"{meth}, N light samples")
            for r in rs:
                if r["method"] == meth:
                    ax.annotate(str(r["samples"]), (r["ms"], r["mean_err"]), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time (ms, without mesh read and view samples)")
        ax.set_ylabel(f"mean |V - V_ref| (V_ref: exact, N {rs[0]['ref_samples']})")
        ax.set_title(scene)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)


if __name__ == "__main__":
    sys.exit(main())
