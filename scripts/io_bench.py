#!/usr/bin/python3
"""I/O benchmark (issue 13): viscell's grid writers and mesh readers against
raw writing and reading of the same bytes on the same machine, in one run.

For each output of `viscell voxelize dragon --res 1024 --mode solid`, the
`write` stage of the JSON report (median of --repeat runs) next to writing the
same bytes raw into a new file: numpy's np.save of the same array (.npy) or a
plain write() of the file's bytes, no fsync; and dd of 1 GiB without and with
conv=fsync for the disk itself. Readers: the `read` stage of
`viscell info` on the dragon as PLY (ascii, as distributed), binary PLY and
OBJ, in MB/s, next to np.load of the 1 GiB array.

Usage: [VISCELL=bin] [VISCELL_BASE=bin] /usr/bin/python3 scripts/io_bench.py [--repeat N] [--res R]
With VISCELL_BASE (an earlier build), every viscell run is repeated with it,
interleaved, and its medians are printed beside ours.
Prints a Markdown table (docs/BENCHMARKS.md keeps the latest figures).
"""
import gzip
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
V = os.environ.get("VISCELL", os.path.join(ROOT, "build", "viscell"))
BASE = os.environ.get("VISCELL_BASE")
DATA = os.path.join(ROOT, "..", "shared", "data")


def arg(name, default):
    return type(default)(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def viscell(args, binary=None):
    r = subprocess.run([binary or V] + args + ["--json", "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(" ".join(args) + ": " + r.stderr)
    return json.loads(r.stdout)


def timed(fn, repeat, fresh=None):
    """Median ms of fn(); with `fresh`, that file is removed before each run (a new file, as an
    atomic writer makes one)."""
    times = []
    for _ in range(repeat):
        if fresh and os.path.exists(fresh):
            os.remove(fresh)
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def raw_write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def main():
    repeat = arg("--repeat", 3)
    res = arg("--res", 1024)
    tmp = tempfile.mkdtemp(dir=os.environ.get("IO_BENCH_DIR"))
    try:
        dragon = os.path.join(tmp, "dragon.ply")
        with gzip.open(os.path.join(DATA, "scans/dragon_vrip.ply.gz"), "rb") as src, open(dragon, "wb") as dst:
            shutil.copyfileobj(src, dst)
        rows = []
        outputs = [("npy (uint8)", "d.npy", []), ("npy --npy-packed", "p.npy", ["--npy-packed"]),
                   ("binvox", "d.binvox", []), ("exr (GPU layout)", "d.exr", []),
                   ("exr --exr-compression rle", "r.exr", ["--exr-compression", "rle"]),
                   ("exr --exr-compression none", "n.exr", ["--exr-compression", "none"]),
                   ("npy (uint8) --fsync", "f.npy", ["--fsync"]),
                   ("npy (uint8), over the previous run's file", "o.npy", [])]
        for label, name, extra in outputs:
            out = os.path.join(tmp, name)
            ms, total, base_ms = [], [], []
            for _ in range(repeat):
                for binary in [V] + ([BASE] if BASE else []):
                    # A new file, as np.save's reference writes one, except on the row that overwrites:
                    # the old file's dirty pages cannot be dropped before the rename, and the kernel
                    # throttles the writer while they are written back.
                    if "previous" not in label and os.path.exists(out):
                        os.remove(out)
                    rep = viscell(["voxelize", dragon, "--res", str(res), "--mode", "solid", "--out", out] + extra,
                                  binary)
                    if binary == V:
                        ms.append(rep["timings_ms"]["write"])
                        total.append(rep["timings_ms"]["total"])
                    else:
                        base_ms.append(rep["timings_ms"]["write"])
            size = os.path.getsize(out)
            blob = open(out, "rb").read()
            if name.endswith(".npy"):
                arr = np.load(out)
                ref_path = os.path.join(tmp, "ref.npy")
                ref = timed(lambda: np.save(ref_path, arr), repeat, fresh=ref_path)
                ref_name = "np.save"
                del arr
            else:
                ref_path = os.path.join(tmp, "ref.bin")
                ref = timed(lambda: raw_write(ref_path, blob), repeat, fresh=ref_path)
                ref_name = "write()"
            del blob
            rows.append((label, size, statistics.median(ms), ref_name, ref, statistics.median(total),
                         statistics.median(base_ms) if base_ms else None))
            os.remove(out)
        for f in ("ref.npy", "ref.bin"):
            if os.path.exists(os.path.join(tmp, f)):
                os.remove(os.path.join(tmp, f))
        # The disk itself: 1 GiB through dd, without and with fsync.
        dd = {}
        for label, flags in (("dd", []), ("dd conv=fsync", ["conv=fsync"])):
            target = os.path.join(tmp, "dd.bin")
            dd[label] = timed(lambda: subprocess.run(["dd", "if=/dev/zero", "of=" + target, "bs=16M", "count=64"] +
                                                     flags, capture_output=True, check=True), repeat)
            os.remove(target)
        # Readers.
        readers = []
        binary_ply = os.path.join(tmp, "dragon_bin.ply")
        obj = os.path.join(tmp, "dragon.obj")
        stl = os.path.join(tmp, "dragon.stl")
        viscell(["convert", dragon, binary_ply])
        viscell(["convert", dragon, obj, "--precision", "9"])
        viscell(["convert", dragon, stl])
        for label, path in (("PLY ascii (as distributed)", dragon), ("PLY binary", binary_ply), ("OBJ", obj),
                            ("STL binary (welded)", stl)):
            ms, base_ms = [], []
            for _ in range(repeat):
                ms.append(viscell(["info", path])["timings_ms"]["read"])
                if BASE:
                    base_ms.append(viscell(["info", path], BASE)["timings_ms"]["read"])
            readers.append((label, os.path.getsize(path), statistics.median(ms),
                            statistics.median(base_ms) if base_ms else None))
        # Mesh writers: `viscell convert` of the binary PLY dragon, stage write, against a raw write of
        # the same bytes into a new file.
        mesh_writers = []
        for label, name, extra in (("PLY binary", "w.ply", []), ("PLY ascii", "wa.ply", ["--ascii"]),
                                   ("OBJ", "w.obj", []), ("OFF", "w.off", []), ("STL binary", "w.stl", []),
                                   ("GLB", "w.glb", []), ("Draco .drc", "w.drc", [])):
            out = os.path.join(tmp, name)
            ms, base_ms = [], []
            for _ in range(repeat):
                for binary in [V] + ([BASE] if BASE else []):
                    if os.path.exists(out):
                        os.remove(out)
                    rep = viscell(["convert", binary_ply, out] + extra, binary)
                    (ms if binary == V else base_ms).append(rep["timings_ms"]["write"])
            blob = open(out, "rb").read()
            ref_path = os.path.join(tmp, "ref.bin")
            ref = timed(lambda: raw_write(ref_path, blob), repeat, fresh=ref_path)
            os.remove(ref_path)
            mesh_writers.append((label, len(blob), statistics.median(ms), ref,
                                 statistics.median(base_ms) if base_ms else None))
            del blob
            os.remove(out)
        big = np.zeros((res, res, res), np.uint8)
        np.save(os.path.join(tmp, "big.npy"), big)
        del big
        np_load = timed(lambda: np.load(os.path.join(tmp, "big.npy")), repeat)

        base_col = " | VISCELL_BASE write ms" if BASE else ""
        print("| output of voxelize --res %d --mode solid | bytes | viscell write ms | raw write of the same bytes | "
              "ms | ratio | whole command ms (read + voxelize + write)%s |" % (res, base_col))
        print("|---|---|---|---|---|---|---|" + ("---|" if BASE else ""))
        for label, size, ms, ref_name, ref, tot, base in rows:
            print("| %s | %d | %.0f | %s | %.0f | %.2f | %.0f%s |" % (label, size, ms, ref_name, ref, ms / ref, tot,
                                                                    " | %.0f" % base if BASE else ""))
        for label, ms in dd.items():
            print("| (disk) %s, 1 GiB | %d | - | - | %.0f | - | -%s |" % (label, 1 << 30, ms, " | -" if BASE else ""))
        print()
        print("| reader (viscell info, stage read) | bytes | ms | MB/s%s |" %
              (" | VISCELL_BASE ms | MB/s" if BASE else ""))
        print("|---|---|---|---|" + ("---|---|" if BASE else ""))
        for label, size, ms, base in readers:
            print("| %s | %d | %.0f | %.0f%s |" % (label, size, ms, size / 1e3 / ms,
                                                 " | %.0f | %.0f" % (base, size / 1e3 / base) if BASE else ""))
        print("| np.load of the %d³ uint8 array | %d | %.0f | %.0f%s |" %
              (res, res**3, np_load, res**3 / 1e3 / np_load, " | - | -" if BASE else ""))
        print()
        print("| mesh writer (viscell convert dragon, stage write) | bytes | ms | raw write() ms | ratio%s |" %
              (" | VISCELL_BASE ms" if BASE else ""))
        print("|---|---|---|---|---|" + ("---|" if BASE else ""))
        for label, size, ms, ref, base in mesh_writers:
            print("| %s | %d | %.0f | %.0f | %.2f%s |" % (label, size, ms, ref, ms / max(ref, 0.5),
                                                         " | %.0f" % base if BASE else ""))
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
