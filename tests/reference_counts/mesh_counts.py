#!/usr/bin/env python3
"""Independent reference counts of the real meshes in ../shared/data.

Written apart from libgeom (own OBJ / PLY / OFF / STL / glTF readers, numpy
only) so that `viscell info` can be checked against it. Definitions follow
libgeom/include/geom/diagnostics.h; see README.md next to this file for the
choices it makes where that header leaves room, and for the disagreements
with ../shared/data/README.md.

Usage: python3 mesh_counts.py [--data DIR] [--out mesh_counts.json] [MESH ...]
"""

import argparse
import base64
import gzip
import hashlib
import json
import math
import os
import re
import struct
import sys
import time
from fractions import Fraction

import numpy as np

try:  # only for the version string and an optional cross-check of vertex counts
    import trimesh
    TRIMESH_VERSION = trimesh.__version__
except Exception:  # pragma: no cover - trimesh is optional
    trimesh = None
    TRIMESH_VERSION = "not installed"

# Every mesh listed in ../shared/data/README.md.
MESHES = [
    "scans/stanford-bunny.obj",
    "scans/bunny-closed.off",
    "scans/armadillo.obj",
    "scans/dragon_vrip.ply.gz",
    "scans/dragon_vrip_res2.ply",
    "scans/dragon_vrip_res3.ply",
    "scans/dragon_vrip_res4.ply",
    "scans/igea.ply",
    "scans/nefertiti.obj",
    "scans/horse.ply",
    "cad/fandisk.obj",
    "cad/spot.obj",
    "cad/gears.stl",
    "broken/bunny-pymeshfix.ply",
    "broken/bunny-trimesh.ply",
    "broken/chair_model.obj",
    "broken/cycloidal.ply",
    "broken/ogre.obj",
    "broken/lato000.ply",
    "broken/conrod.stl",
    "broken/cat_01.stl",
    "broken/heart.stl",
    "broken/mech-holes-shark.off",
    "broken/blobby-shuffled.off",
    "scenes/sponza_dabrovic.obj",
    "scenes/balloon/scene.gltf",
    "scenes/smallpine/scene.gltf",
    "scenes/legocar.obj",
    "scenes/office_chair.obj",
]


class MeshData:
    """What a reader returns: positions (N,3) float64 and polygons.

    `tris` holds the faces that are triangles (M,3 int64) and `polys` the
    larger polygons as lists of indices, in file order via `face_order`.
    """

    def __init__(self):
        self.positions = np.zeros((0, 3))
        self.faces = []  # list of np.int64 arrays (each a polygon), or None
        self.tris = None  # (M,3) int64 when every face is a triangle
        self.notes = []
        self.extra = {}


# --------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------

def read_obj(data):
    """OBJ: `v` lines give positions (x y z, extra values ignored), `f` lines
    polygons of position indices (1-based, negative = relative)."""
    text = data.decode("utf-8", errors="replace")
    pos = []
    faces = []
    vt_count = 0
    vn_count = 0
    corner_keys = set()  # (v, vt, vn) index tuples, for corner splitting
    uvs = []
    has_vt = False
    for line in text.splitlines():
        # Line continuation is not used by our data; comments start with '#'.
        s = line.strip()
        if not s or s[0] == "#":
            continue
        parts = s.split()
        tag = parts[0]
        if tag == "v":
            pos.append((float(parts[1]), float(parts[2]), float(parts[3])))
        elif tag == "vt":
            vt_count += 1
            uvs.append((float(parts[1]), float(parts[2]) if len(parts) > 2 else 0.0))
        elif tag == "vn":
            vn_count += 1
        elif tag == "f":
            idx = []
            for c in parts[1:]:
                fields = c.split("/")
                vi = int(fields[0])
                vi = vi - 1 if vi > 0 else len(pos) + vi
                ti = -1
                ni = -1
                if len(fields) > 1 and fields[1]:
                    t = int(fields[1])
                    ti = t - 1 if t > 0 else vt_count + t
                    has_vt = True
                if len(fields) > 2 and fields[2]:
                    n = int(fields[2])
                    ni = n - 1 if n > 0 else vn_count + n
                idx.append(vi)
                corner_keys.add((vi, ti, ni))
            if len(idx) < 3:
                raise ValueError("face with fewer than 3 vertices")
            faces.append(idx)
    m = MeshData()
    m.positions = np.array(pos, dtype=np.float64).reshape(-1, 3)
    m.faces = faces
    m.extra["obj_vt"] = vt_count
    m.extra["obj_vn"] = vn_count
    m.extra["obj_corner_tuples"] = len(corner_keys)
    if has_vt:
        # Distinct (position index, uv value): what a per-vertex writer needs
        # when it splits texture seams.
        uv_by_value = set()
        for vi, ti, _ in corner_keys:
            uv_by_value.add((vi, uvs[ti] if ti >= 0 else None))
        m.extra["obj_position_uv_pairs"] = len(uv_by_value)
    return m


def read_off(data):
    """OFF (also COFF/NOFF...): counts line, vertices, then `n i0 .. in-1 [colour]`."""
    text = data.decode("utf-8", errors="replace")
    tokens = []
    for line in text.splitlines():
        h = line.find("#")
        if h >= 0:
            line = line[:h]
        tokens.extend(line.split())
    if not tokens[0].endswith("OFF"):
        raise ValueError("not an OFF file")
    i = 1
    nv, nf = int(tokens[i]), int(tokens[i + 1])
    i += 3
    # Vertex lines may carry colours; OFF has no per-line marker, so read
    # the vertex block assuming 3 values per vertex unless the header says C/N.
    head = tokens[0]
    per_vertex = 3 + (3 if "N" in head[:-3] else 0) + (4 if "C" in head[:-3] else 0)
    vals = np.array(tokens[i:i + nv * per_vertex], dtype=np.float64).reshape(nv, per_vertex)
    i += nv * per_vertex
    faces = []
    for _ in range(nf):
        n = int(tokens[i])
        faces.append([int(t) for t in tokens[i + 1:i + 1 + n]])
        i += 1 + n
        # Skip an optional face colour: count tokens up to the next face is not
        # possible without line structure; our OFF files have none (checked).
    m = MeshData()
    m.positions = vals[:, :3].copy()
    m.faces = faces
    if i != len(tokens):
        m.notes.append("OFF: %d trailing tokens (face colours?)" % (len(tokens) - i))
    return m


PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


# --ply-ascii-float-as-double: read an ASCII `float` property as the nearest
# double of its text instead of the nearest float32 (see README.md).
PLY_ASCII_FLOAT_AS_DOUBLE = False


def read_ply(data):
    """PLY ascii / binary (both endians): vertex x y z as declared (a `float`
    property is a float32 value, also in ASCII files), `face` lists and
    `tristrips` (-1 restarts a strip; orientation alternates)."""
    end = data.find(b"end_header")
    nl = data.find(b"\n", end)
    header = data[:end].decode("ascii").splitlines()
    body = data[nl + 1:]
    fmt = None
    elements = []  # (name, count, [(name, kind, type, count_type)])
    for line in header:
        p = line.split()
        if not p:
            continue
        if p[0] == "format":
            fmt = p[1]
        elif p[0] == "element":
            elements.append((p[1], int(p[2]), []))
        elif p[0] == "property":
            if p[1] == "list":
                elements[-1][2].append((p[4], "list", PLY_TYPES[p[3]], PLY_TYPES[p[2]]))
            else:
                elements[-1][2].append((p[2], "scalar", PLY_TYPES[p[1]], None))
    values = {}
    if fmt == "ascii":
        toks = body.split()
        at = 0
        for name, count, props in elements:
            has_list = any(k == "list" for _, k, _, _ in props)
            if not has_list:
                n = len(props)
                block = toks[at:at + count * n]
                at += count * n
                cols = {}
                arr = np.array(block, dtype=object).reshape(count, n) if count else np.zeros((0, n), dtype=object)
                for j, (pn, _, pt, _) in enumerate(props):
                    # float() is correctly rounded; a float32 property is then
                    # rounded once more (no double-rounding issue for decimals
                    # of <= 9 digits, which is what these files hold).
                    if pt[0] == "f":
                        col = np.array([float(x) for x in arr[:, j]], dtype=np.float64)
                        cols[pn] = col if PLY_ASCII_FLOAT_AS_DOUBLE else col.astype(pt).astype(np.float64)
                    else:
                        cols[pn] = np.array([int(x) for x in arr[:, j]], dtype=np.int64)
                values[name] = cols
            else:
                rows = {pn: [] for pn, _, _, _ in props}
                for _ in range(count):
                    for pn, kind, pt, _ in props:
                        if kind == "list":
                            n = int(toks[at])
                            rows[pn].append([int(x) for x in toks[at + 1:at + 1 + n]])
                            at += 1 + n
                        else:
                            rows[pn].append(toks[at])
                            at += 1
                values[name] = rows
    else:
        endian = "<" if fmt == "binary_little_endian" else ">"
        at = 0
        for name, count, props in elements:
            has_list = any(k == "list" for _, k, _, _ in props)
            if not has_list:
                dt = np.dtype([(pn, endian + pt) for pn, _, pt, _ in props])
                arr = np.frombuffer(body, dtype=dt, count=count, offset=at)
                at += dt.itemsize * count
                values[name] = {pn: arr[pn].astype(np.float64) if pt[0] == "f" else arr[pn].astype(np.int64)
                                for pn, _, pt, _ in props}
                continue
            # Fast path: every list has the length of the first record.
            first_counts = []
            off = at
            for pn, kind, pt, ct in props:
                if kind == "list":
                    c = np.frombuffer(body, dtype=endian + ct, count=1, offset=off)[0]
                    first_counts.append(int(c))
                    off += np.dtype(ct).itemsize + int(c) * np.dtype(pt).itemsize
                else:
                    off += np.dtype(pt).itemsize
            fields = []
            li = 0
            for pn, kind, pt, ct in props:
                if kind == "list":
                    fields.append((pn + "__n", endian + ct))
                    fields.append((pn, endian + pt, (first_counts[li],)))
                    li += 1
                else:
                    fields.append((pn, endian + pt))
            dt = np.dtype(fields)
            ok = at + dt.itemsize * count <= len(body)
            if ok:
                arr = np.frombuffer(body, dtype=dt, count=count, offset=at)
                li = 0
                for pn, kind, _, _ in props:
                    if kind == "list":
                        ok = ok and bool(np.all(arr[pn + "__n"] == first_counts[li]))
                        li += 1
            if ok:
                at += dt.itemsize * count
                values[name] = {pn: arr[pn].astype(np.int64) for pn, kind, _, _ in props if kind == "list"}
                continue
            rows = {pn: [] for pn, _, _, _ in props}
            for _ in range(count):
                for pn, kind, pt, ct in props:
                    if kind == "list":
                        c = int(np.frombuffer(body, dtype=endian + ct, count=1, offset=at)[0])
                        at += np.dtype(ct).itemsize
                        rows[pn].append(np.frombuffer(body, dtype=endian + pt, count=c, offset=at).astype(np.int64))
                        at += c * np.dtype(pt).itemsize
                    else:
                        at += np.dtype(pt).itemsize
            values[name] = rows
    m = MeshData()
    v = values["vertex"]
    m.positions = np.stack([np.asarray(v["x"], dtype=np.float64), np.asarray(v["y"], dtype=np.float64),
                            np.asarray(v["z"], dtype=np.float64)], axis=1)
    if "face" in values:
        f = values["face"]
        key = "vertex_indices" if "vertex_indices" in f else "vertex_index"
        lists = f[key]
        if isinstance(lists, np.ndarray) and lists.ndim == 2 and lists.shape[1] == 3:
            m.tris = lists.astype(np.int64)
        else:
            m.faces = [list(map(int, x)) for x in lists]
    elif "tristrips" in values:
        strips = values["tristrips"]["vertex_indices"]
        tris = []
        dropped = 0
        total = 0
        for s in strips:
            s = list(map(int, s))
            run = []
            for idx in s + [-1]:
                if idx < 0:
                    for k in range(2, len(run)):
                        a, b, c = run[k - 2], run[k - 1], run[k]
                        if k % 2:  # odd triangles of a strip are flipped
                            a, b = b, a
                        total += 1
                        if a == b or b == c or a == c:
                            dropped += 1  # stitching triangle of the strip
                            continue
                        tris.append((a, b, c))
                    run = []
                else:
                    run.append(idx)
        m.tris = np.array(tris, dtype=np.int64).reshape(-1, 3)
        m.notes.append("PLY tristrips: %d strip triangles, %d with a repeated index dropped" % (total, dropped))
        m.extra["strip_triangles_total"] = total
        m.extra["strip_triangles_dropped"] = dropped
    return m


def read_stl(data):
    """STL (binary or ASCII), welded by exact position equality (first
    appearance order; -0.0 equals +0.0)."""
    is_binary = True
    if len(data) >= 84:
        n = struct.unpack("<I", data[80:84])[0]
        is_binary = (84 + 50 * n == len(data))
    else:
        is_binary = False
    if is_binary:
        n = struct.unpack("<I", data[80:84])[0]
        dt = np.dtype([("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])
        arr = np.frombuffer(data, dtype=dt, count=n, offset=84)
        corners = arr["v"].reshape(-1, 3).astype(np.float64)
    else:
        text = data.decode("ascii", errors="replace")
        nums = re.findall(r"^\s*vertex\s+(\S+)\s+(\S+)\s+(\S+)", text, flags=re.M)
        corners = np.array(nums, dtype=np.float64).reshape(-1, 3)
    corners = corners + 0.0  # turns -0.0 into +0.0
    # np.unique on rows via a void view compares bytes; -0.0 is gone, so
    # byte equality is value equality here (no NaN in these files).
    keys = np.ascontiguousarray(corners).view(np.dtype((np.void, 24))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    # Renumber in order of first appearance.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    m = MeshData()
    m.positions = corners[first[order]]
    m.tris = rank[inverse.ravel()].reshape(-1, 3).astype(np.int64)
    m.extra["stl_binary"] = bool(is_binary)
    return m


GLTF_COMPONENT = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
GLTF_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_gltf(data, path):
    """glTF 2.0 (.gltf + .bin; data: URIs): the default scene flattened, each
    node's TRIANGLES primitives appended with the node's world transform
    applied in float64 (column-major matrices or TRS)."""
    if data[:4] == b"glTF":
        jlen = struct.unpack("<I", data[12:16])[0]
        g = json.loads(data[20:20 + jlen])
        bin_chunk = data[20 + jlen + 8:]
    else:
        g = json.loads(data)
        bin_chunk = None
    base = os.path.dirname(path)
    buffers = []
    for b in g.get("buffers", []):
        uri = b.get("uri")
        if uri is None:
            buffers.append(bin_chunk)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            with open(os.path.join(base, uri), "rb") as fh:
                buffers.append(fh.read())

    def accessor(i):
        a = g["accessors"][i]
        bv = g["bufferViews"][a["bufferView"]]
        buf = buffers[bv["buffer"]]
        nc = GLTF_NCOMP[a["type"]]
        ct = np.dtype("<" + GLTF_COMPONENT[a["componentType"]])
        stride = bv.get("byteStride") or ct.itemsize * nc
        off = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
        out = np.empty((a["count"], nc), dtype=ct)
        for k in range(nc):
            out[:, k] = np.ndarray((a["count"],), dtype=ct, buffer=buf, offset=off + k * ct.itemsize, strides=(stride,))
        return out

    def local_matrix(n):
        if "matrix" in n:
            return np.array(n["matrix"], dtype=np.float64).reshape(4, 4).T
        t = np.array(n.get("translation", [0, 0, 0]), dtype=np.float64)
        q = n.get("rotation", [0, 0, 0, 1])
        s = np.array(n.get("scale", [1, 1, 1]), dtype=np.float64)
        x, y, z, w = q
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        mtx = np.eye(4)
        mtx[:3, :3] = r * s[None, :]
        mtx[:3, 3] = t
        return mtx

    pos_all, pos_local, tris_all = [], [], []
    count = 0

    def visit(ni, parent):
        nonlocal count
        n = g["nodes"][ni]
        world = parent @ local_matrix(n)
        if "mesh" in n:
            for prim in g["meshes"][n["mesh"]]["primitives"]:
                if prim.get("mode", 4) != 4:
                    continue
                p = accessor(prim["attributes"]["POSITION"]).astype(np.float64)
                if "indices" in prim:
                    idx = accessor(prim["indices"]).astype(np.int64).reshape(-1, 3)
                else:
                    idx = np.arange(len(p), dtype=np.int64).reshape(-1, 3)
                hp = np.concatenate([p, np.ones((len(p), 1))], axis=1)
                pos_all.append((hp @ world.T)[:, :3])
                pos_local.append(p)
                tris_all.append(idx + count)
                count += len(p)
        for c in n.get("children", []):
            visit(c, world)

    scene = g["scenes"][g.get("scene", 0)]
    for r in scene["nodes"]:
        visit(r, np.eye(4))
    m = MeshData()
    m.positions = np.concatenate(pos_all)
    m.tris = np.concatenate(tris_all)
    m.extra["gltf_local_positions"] = np.concatenate(pos_local)
    return m


def read_mesh(path):
    with open(path, "rb") as fh:
        raw = fh.read()
    data = gzip.decompress(raw) if path.endswith(".gz") else raw
    name = path[:-3] if path.endswith(".gz") else path
    ext = name.rsplit(".", 1)[-1].lower()
    if ext == "obj":
        m = read_obj(data)
    elif ext == "off":
        m = read_off(data)
    elif ext == "ply":
        m = read_ply(data)
    elif ext == "stl":
        m = read_stl(data)
    elif ext in ("gltf", "glb"):
        m = read_gltf(data, path)
    else:
        raise ValueError("unknown format " + ext)
    return m, raw, data


# --------------------------------------------------------------------------
# Triangulation
# --------------------------------------------------------------------------

def fan(face, start=0):
    n = len(face)
    f = face[start:] + face[:start]
    return [(f[0], f[k], f[k + 1]) for k in range(1, n - 1)]


def newell_normal(p):
    q = np.roll(p, -1, axis=0)
    return np.array([np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
                     np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
                     np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1]))])


def project2d(p):
    """The polygon in the plane of its Newell normal (orientation kept)."""
    nrm = newell_normal(p)
    ln = np.linalg.norm(nrm)
    if ln == 0:
        return None
    nrm = nrm / ln
    a = np.array([1.0, 0, 0]) if abs(nrm[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(nrm, a)
    u /= np.linalg.norm(u)
    v = np.cross(nrm, u)
    return np.stack([p @ u, p @ v], axis=1)


def polygon_kind(p):
    """'convex' (every turn clearly positive in the Newell plane),
    'nonconvex' (a turn clearly negative), or 'borderline'."""
    q = project2d(p)
    if q is None:
        return "borderline"
    n = len(q)
    scale = float(np.max(np.abs(q - q.mean(axis=0)))) or 1.0
    kinds = set()
    for i in range(n):
        a, b, c = q[i - 1], q[i], q[(i + 1) % n]
        t = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if t > 1e-12 * scale * scale:
            kinds.add("+")
        elif t < -1e-12 * scale * scale:
            kinds.add("-")
        else:
            kinds.add("0")
    if kinds == {"+"}:
        return "convex"
    return "nonconvex" if "-" in kinds else "borderline"


def ear_clip(p):
    """Plain ear clipping in the Newell plane (an alternative triangulation,
    used only to see which counts depend on the triangulation)."""
    q = project2d(p)
    n = len(p)
    if q is None:
        return fan(list(range(n)))
    idx = list(range(n))
    out = []

    def cross(a, b, c):
        return (q[b][0] - q[a][0]) * (q[c][1] - q[a][1]) - (q[b][1] - q[a][1]) * (q[c][0] - q[a][0])

    guard = 0
    while len(idx) > 3 and guard < 10 * n * n:
        guard += 1
        found = False
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            if cross(a, b, c) <= 0:
                continue
            inside = False
            for j in idx:
                if j in (a, b, c):
                    continue
                if cross(a, b, j) >= 0 and cross(b, c, j) >= 0 and cross(c, a, j) >= 0:
                    inside = True
                    break
            if inside:
                continue
            out.append((a, b, c))
            idx.pop(k)
            found = True
            break
        if not found:
            return fan(list(range(n)))
    out.append(tuple(idx))
    return out


def triangulate(m, mode="fan"):
    """(M,3) triangles of the mesh. Polygons are fanned from corner 0
    ('fan'), fanned from corner 1 ('fan1'), ear-clipped ('ear'), or fanned
    when clearly convex and ear-clipped otherwise, the libgeom policy
    ('hybrid'; 'hybrid_rot' starts the ear search at another corner)."""
    if m.tris is not None:
        return m.tris
    out = []
    for f in m.faces:
        if len(f) == 3:
            out.append(tuple(f))
        elif mode == "fan":
            out.extend(fan(f))
        elif mode == "fan1":
            out.extend(fan(f, 1))
        elif mode.startswith("hybrid") and polygon_kind(m.positions[f]) == "convex":
            out.extend(fan(f))
        else:
            rot = len(f) // 2 if mode == "hybrid_rot" else 0
            g = f[rot:] + f[:rot]
            local = ear_clip(m.positions[g])
            out.extend((g[a], g[b], g[c]) for a, b, c in local)
    return np.array(out, dtype=np.int64).reshape(-1, 3)


# --------------------------------------------------------------------------
# Diagnostics
# --------------------------------------------------------------------------

def components_of(n, u, v):
    """Union-find by hooking roots to the smaller root, with full path
    compression each round. Returns a root label per node."""
    parent = np.arange(n, dtype=np.int64)
    u = np.asarray(u, dtype=np.int64)
    v = np.asarray(v, dtype=np.int64)
    while True:
        pu = parent[u]
        pv = parent[v]
        mask = pu != pv
        if not mask.any():
            return parent
        hi = np.maximum(pu[mask], pv[mask])
        lo = np.minimum(pu[mask], pv[mask])
        np.minimum.at(parent, hi, lo)
        while True:
            pp = parent[parent]
            if np.array_equal(pp, parent):
                break
            parent = pp


def exact_int_coords(p):
    """Every double as an integer times 2**e (e common): exact arithmetic in
    Python ints. Returns (list of (x,y,z) ints, e)."""
    flat = p.ravel()
    nz = flat[flat != 0]
    if len(nz) == 0:
        return [(0, 0, 0)] * len(p), 0
    _, ex = np.frexp(nz)
    e = int(ex.min()) - 53  # every double is an integer multiple of 2**e
    ints = [int(Fraction(float(x)) * (Fraction(2) ** -e)) for x in flat]
    return [tuple(ints[3 * i:3 * i + 3]) for i in range(len(p))], e


def diagnose(P, T):
    """Counts of diagnostics.h for positions P (N,3) and triangles T (M,3)."""
    N = len(P)
    M = len(T)
    out = {}
    out["vertices"] = int(N)
    out["triangles"] = int(M)
    out["bbox"] = {"min": [float(x) for x in P.min(axis=0)], "max": [float(x) for x in P.max(axis=0)]}
    used = np.zeros(N, dtype=bool)
    used[T.ravel()] = True
    out["unreferenced_vertices"] = int(N - used.sum())
    if used.any() and not used.all():
        out["bbox_of_referenced_vertices"] = {"min": [float(x) for x in P[used].min(axis=0)],
                                              "max": [float(x) for x in P[used].max(axis=0)]}

    # Components through shared vertices (referenced vertices only).
    root = components_of(N, np.concatenate([T[:, 0], T[:, 1]]), np.concatenate([T[:, 1], T[:, 2]]))
    out["components"] = int(len(np.unique(root[used])))
    out["components_with_isolated_vertices"] = int(len(np.unique(root)))

    # Triangle sides (a -> b), dropping sides whose ends are equal.
    a = T.ravel()
    b = T[:, [1, 2, 0]].ravel()
    tri = np.repeat(np.arange(M), 3)
    # canonical corner: the first position in the triangle holding that index
    canon = np.tile(np.arange(3), (M, 1))
    canon[:, 1] = np.where(T[:, 1] == T[:, 0], 0, 1)
    canon[:, 2] = np.where(T[:, 2] == T[:, 0], 0, np.where(T[:, 2] == T[:, 1], canon[:, 1], 2))
    ca = (3 * np.arange(M)[:, None] + canon).ravel()  # corner of side start
    cb = (3 * np.arange(M)[:, None] + canon[:, [1, 2, 0]]).ravel()  # corner of side end
    keep = a != b
    a, b, tri, ca, cb = a[keep], b[keep], tri[keep], ca[keep], cb[keep]
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    key = lo * N + hi
    order = np.argsort(key, kind="stable")
    key_s = key[order]
    uniq, start, counts = np.unique(key_s, return_index=True, return_counts=True)
    out["edges"] = int(len(uniq))
    out["boundary_edges"] = int(np.sum(counts == 1))
    out["non_manifold_edges"] = int(np.sum(counts >= 3))
    # Orientation of 2-sided edges: once in each direction?
    fwd = (a < b)[order]
    fwd_per_edge = np.add.reduceat(fwd.astype(np.int64), start) if len(start) else np.zeros(0, dtype=np.int64)
    two = counts == 2
    inconsistent = int(np.sum(two & (fwd_per_edge != 1)))
    out["inconsistent_edges"] = inconsistent
    out["consistently_oriented"] = bool(inconsistent == 0)
    out["closed"] = bool(out["boundary_edges"] == 0 and out["non_manifold_edges"] == 0 and M > 0)

    # Boundary loops (diagnostics.h): connected components of the graph of
    # boundary edges; loops touching at a vertex count once.
    bkeys = uniq[counts == 1]
    blo = bkeys // N
    bhi = bkeys % N
    nb = len(bkeys)
    if nb:
        ev = np.concatenate([blo, bhi])
        deg = np.bincount(ev, minlength=N)
        out["boundary_vertices_deg_gt2"] = int(np.sum(deg > 2))
        out["boundary_vertices_odd_degree"] = int(np.sum(deg % 2 == 1))
        groot = components_of(N, blo, bhi)
        out["boundary_loops"] = int(len(np.unique(groot[np.unique(ev)])))
    else:
        out["boundary_loops"] = 0
        out["boundary_vertices_deg_gt2"] = 0
        out["boundary_vertices_odd_degree"] = 0

    # Non-manifold vertices: fans = corner classes joined across shared edges.
    ca_s, cb_s = ca[order], cb[order]
    grp_first = np.repeat(start, counts)
    # Side k of an edge group: its start and end corners sit at the edge's lo
    # or hi vertex depending on direction; join each with the group's first
    # side's corner at the same vertex.
    lo_corner = np.where(fwd, ca_s, cb_s)
    hi_corner = np.where(fwd, cb_s, ca_s)
    j1 = np.concatenate([lo_corner, hi_corner])
    j2 = np.concatenate([lo_corner[grp_first], hi_corner[grp_first]])
    croot = components_of(3 * M, j1, j2)
    corner_ids = (3 * np.arange(M)[:, None] + canon)
    real = (canon == np.arange(3)[None, :]).ravel()
    cid = corner_ids.ravel()[real]
    cvert = T.ravel()[real]
    pairs = np.unique(np.stack([cvert, croot[cid]], axis=1), axis=0)
    fans = np.bincount(pairs[:, 0], minlength=N)
    nm_vert = fans >= 2
    nme = uniq[counts >= 3]
    nm_vert[nme // N] = True
    nm_vert[nme % N] = True
    out["non_manifold_vertices"] = int(nm_vert.sum())
    out["multi_fan_vertices"] = int(np.sum(fans >= 2))

    # Degenerate triangles: repeated index, or exactly collinear corners.
    rep = (T[:, 0] == T[:, 1]) | (T[:, 1] == T[:, 2]) | (T[:, 0] == T[:, 2])
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    d1 = B - A
    d2 = C - A
    cr = np.cross(d1, d2)
    perm = np.stack([np.abs(d1[:, 1] * d2[:, 2]) + np.abs(d1[:, 2] * d2[:, 1]),
                     np.abs(d1[:, 2] * d2[:, 0]) + np.abs(d1[:, 0] * d2[:, 2]),
                     np.abs(d1[:, 0] * d2[:, 1]) + np.abs(d1[:, 1] * d2[:, 0])], axis=1)
    # A generous filter (Shewchuk's bound is ~3.3e-16 * perm): anything not
    # clearly non-zero in every component is decided exactly.
    maybe = np.all(np.abs(cr) <= 1e-9 * perm, axis=1) & ~rep
    cand = np.nonzero(maybe)[0]
    collinear = 0
    for t in cand:
        pa, pb, pc = ([Fraction(float(x)) for x in P[T[t, k]]] for k in range(3))
        u = [pb[i] - pa[i] for i in range(3)]
        w = [pc[i] - pa[i] for i in range(3)]
        c = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        if c == (0, 0, 0):
            collinear += 1
    out["degenerate_triangles"] = int(rep.sum() + collinear)
    out["degenerate_repeated_index"] = int(rep.sum())
    out["degenerate_collinear"] = int(collinear)
    out["collinear_candidates_checked_exactly"] = int(len(cand))

    # Duplicates: same sorted index triple as an earlier triangle.
    st = np.sort(T, axis=1)
    out["duplicate_triangles"] = int(M - len(np.unique(st, axis=0)))
    # Same vertex *set* (so (a,a,b) equals (a,b,b)): recorded to show whether
    # the multiset / set reading of the definition matters.
    sets = set()
    dup_set = 0
    if rep.any():
        for t in range(M):
            s = frozenset(T[t].tolist())
            if s in sets:
                dup_set += 1
            sets.add(s)
        out["duplicate_triangles_by_set"] = dup_set

    # Area (double per triangle, exact-ish sum).
    out["area"] = math.fsum(0.5 * np.sqrt(np.einsum("ij,ij->i", cr, cr)))

    # Signed volume (divergence theorem), exactly, then rounded once; only for
    # closed, consistently oriented meshes (diagnostics.h).
    if out["closed"] and out["consistently_oriented"]:
        vol, cond = exact_volume(P, T)
        out["volume"] = vol
        # How much cancellation a naive double sum faces: sum |terms| / |V|.
        out["volume_condition"] = cond
    else:
        out["volume"] = None
    return out


def exact_volume(P, T):
    """sum a.(b x c) / 6 over the triangles, in exact integer arithmetic on
    the doubles of P, rounded once; and sum |terms| / |sum|."""
    ints, e = exact_int_coords(P)
    total = 0
    abs_total = 0.0
    for t in T.tolist():
        ax, ay, az = ints[t[0]]
        bx, by, bz = ints[t[1]]
        cx, cy, cz = ints[t[2]]
        d = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
        total += d
        abs_total += abs(float(d))
    vol = Fraction(total) * Fraction(2) ** (3 * e) / 6
    cond = (abs_total * 2.0 ** (3 * e) / 6) / abs(float(vol)) if vol != 0 else None
    return float(vol), cond


def diagnose_slow(P, T):
    """The same counts by plain Python dictionaries, with every collinearity
    decided exactly (no filter): a check of `diagnose` (--self-check)."""
    N = len(P)
    T = T.tolist()
    parent = list(range(N))

    def find(x, par):
        while par[x] != x:
            par[x] = par[par[x]]
            x = par[x]
        return x

    def union(x, y, par):
        rx, ry = find(x, par), find(y, par)
        if rx != ry:
            par[max(rx, ry)] = min(rx, ry)

    for a, b, c in T:
        union(a, b, parent)
        union(b, c, parent)
    used = {v for t in T for v in t}
    out = {"vertices": N, "triangles": len(T)}
    out["bbox"] = {"min": [min(p[k] for p in P.tolist()) for k in range(3)],
                   "max": [max(p[k] for p in P.tolist()) for k in range(3)]}
    out["components"] = len({find(v, parent) for v in used})
    sides = {}
    for t, (a, b, c) in enumerate(T):
        for x, y in ((a, b), (b, c), (c, a)):
            if x != y:
                sides.setdefault((min(x, y), max(x, y)), []).append((t, x, y))
    out["boundary_edges"] = sum(1 for s in sides.values() if len(s) == 1)
    out["non_manifold_edges"] = sum(1 for s in sides.values() if len(s) >= 3)
    incons = sum(1 for s in sides.values() if len(s) == 2 and s[0][1] == s[1][1])
    out["consistently_oriented"] = incons == 0
    out["closed"] = out["boundary_edges"] == 0 and out["non_manifold_edges"] == 0 and len(T) > 0
    bnd = [e for e, s in sides.items() if len(s) == 1]
    bid = {e: i for i, e in enumerate(bnd)}
    inc = {}
    for e in bnd:
        inc.setdefault(e[0], []).append((e[1], bid[e]))
        inc.setdefault(e[1], []).append((e[0], bid[e]))
    # Boundary loops: components of the boundary-edge graph, by union-find on vertices.
    bpar = {}
    for e in bnd:
        bpar.setdefault(e[0], e[0])
        bpar.setdefault(e[1], e[1])
    def bfind(x):
        while bpar[x] != x:
            bpar[x] = bpar[bpar[x]]
            x = bpar[x]
        return x
    for e in bnd:
        ra, rb = bfind(e[0]), bfind(e[1])
        if ra != rb:
            bpar[max(ra, rb)] = min(ra, rb)
    out["boundary_loops"] = len({bfind(v) for v in bpar})
    at = {}
    for t, tri in enumerate(T):
        for v in set(tri):
            at.setdefault(v, []).append(t)
    on_nm = set()
    for e, s in sides.items():
        if len(s) >= 3:
            on_nm.update(e)
    nmv = 0
    for v, ts in at.items():
        tpar = {t: t for t in ts}

        def f2(x):
            while tpar[x] != x:
                x = tpar[x]
            return x
        for t in ts:
            for x in set(T[t]):
                if x == v:
                    continue
                for (t2, _, _) in sides.get((min(v, x), max(v, x)), []):
                    r1, r2 = f2(t), f2(t2)
                    if r1 != r2:
                        tpar[max(r1, r2)] = min(r1, r2)
        if len({f2(t) for t in ts}) >= 2 or v in on_nm:
            nmv += 1
    out["non_manifold_vertices"] = nmv
    ints, e = exact_int_coords(P)
    deg = 0
    for a, b, c in T:
        if a == b or b == c or a == c:
            deg += 1
            continue
        pa, pb, pc = ints[a], ints[b], ints[c]
        u = [pb[i] - pa[i] for i in range(3)]
        w = [pc[i] - pa[i] for i in range(3)]
        if (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]) == (0, 0, 0):
            deg += 1
    out["degenerate_triangles"] = deg
    seen = set()
    dup = 0
    for t in T:
        k = tuple(sorted(t))
        if k in seen:
            dup += 1
        seen.add(k)
    out["duplicate_triangles"] = dup
    area = 0.0
    vol = 0.0
    Pl = P.tolist()
    for a, b, c in T:
        pa, pb, pc = Pl[a], Pl[b], Pl[c]
        u = [pb[i] - pa[i] for i in range(3)]
        w = [pc[i] - pa[i] for i in range(3)]
        cr = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        area += 0.5 * math.sqrt(cr[0] ** 2 + cr[1] ** 2 + cr[2] ** 2)
        vol += (pa[0] * (pb[1] * pc[2] - pb[2] * pc[1]) + pa[1] * (pb[2] * pc[0] - pb[0] * pc[2])
                + pa[2] * (pb[0] * pc[1] - pb[1] * pc[0])) / 6.0
    out["area"] = area
    out["volume"] = vol if out["closed"] and out["consistently_oriented"] else None
    return out


def self_check(name, fast, slow):
    """Differences between the two implementations (empty when they agree)."""
    bad = []
    for k in PUBLIC_KEYS:
        x, y = fast[k], slow[k]
        if k in ("area", "volume") and x is not None and y is not None:
            if abs(x - y) > 1e-9 * max(abs(x), abs(y)):
                bad.append("%s: %r vs %r" % (k, x, y))
        elif x != y:
            bad.append("%s: %r vs %r" % (k, x, y))
    return bad


ALT_TRIANGULATIONS = ("fan1", "ear", "hybrid", "hybrid_rot")

PUBLIC_KEYS = ["vertices", "triangles", "bbox", "components", "boundary_edges", "boundary_loops",
               "non_manifold_edges", "non_manifold_vertices", "degenerate_triangles",
               "duplicate_triangles", "consistently_oriented", "closed", "area", "volume"]


def polygon_report(m):
    """Which faces are polygons, and whether any would be ear-clipped."""
    if m.tris is not None:
        return None
    sizes = {}
    kinds = {"convex": 0, "nonconvex": 0, "borderline": 0}
    nonplanar = 0
    diag_clash = 0
    side_set = set()
    for f in m.faces:
        for k in range(len(f)):
            x, y = f[k], f[(k + 1) % len(f)]
            side_set.add((min(x, y), max(x, y)))
    diag_seen = {}
    for fi, f in enumerate(m.faces):
        sizes[len(f)] = sizes.get(len(f), 0) + 1
        if len(f) == 3:
            continue
        p = m.positions[f]
        kinds[polygon_kind(p)] += 1
        nrm = newell_normal(p)
        ln = np.linalg.norm(nrm)
        if ln > 0:
            d = (p - p.mean(axis=0)) @ (nrm / ln)
            if np.max(np.abs(d)) > 1e-9 * max(1.0, float(np.max(np.abs(p)))):
                nonplanar += 1
        n = len(f)
        for i in range(n):
            for j in range(i + 2, n):
                if i == 0 and j == n - 1:
                    continue
                e = (min(f[i], f[j]), max(f[i], f[j]))
                if e in side_set or diag_seen.get(e, fi) != fi:
                    diag_clash += 1
                diag_seen[e] = fi
    return {"face_sizes": {str(k): v for k, v in sorted(sizes.items())},
            "polygons_convex": kinds["convex"], "polygons_nonconvex": kinds["nonconvex"],
            "polygons_borderline": kinds["borderline"], "polygons_nonplanar": nonplanar,
            "possible_diagonals_clashing_with_other_edges": diag_clash}


def sha256(b):
    return hashlib.sha256(b).hexdigest()


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=os.path.normpath(os.path.join(here, "../../../shared/data")))
    ap.add_argument("--out", default=os.path.join(here, "mesh_counts.json"))
    ap.add_argument("--self-check", action="store_true",
                    help="also run the plain-Python diagnose on meshes under 150k triangles and compare")
    ap.add_argument("--ply-ascii-float-as-double", action="store_true",
                    help="read ASCII PLY float properties as doubles (default: as float32, like binary PLY)")
    ap.add_argument("meshes", nargs="*")
    args = ap.parse_args()
    global PLY_ASCII_FLOAT_AS_DOUBLE
    PLY_ASCII_FLOAT_AS_DOUBLE = args.ply_ascii_float_as_double
    names = args.meshes or MESHES
    result = {"source": "tests/reference_counts/mesh_counts.py (numpy %s, trimesh %s)" % (
        ".".join(np.__version__.split(".")[:2]), TRIMESH_VERSION),
        "ply_ascii_float": "double" if PLY_ASCII_FLOAT_AS_DOUBLE else "float32", "meshes": {}}
    for name in names:
        t0 = time.time()
        path = os.path.join(args.data, name)
        m, raw, data = read_mesh(path)
        T = triangulate(m, "fan")
        d = diagnose(m.positions, T)
        rec = {k: d[k] for k in PUBLIC_KEYS}
        if args.self_check and len(T) < 150000:
            bad = self_check(name, d, diagnose_slow(m.positions, T))
            print("self-check %s: %s" % (name, "; ".join(bad) if bad else "agree"), file=sys.stderr)
            if bad:
                sys.exit(1)
        rec["sha256"] = sha256(raw)
        rec["bytes"] = len(raw)
        if name.endswith(".gz"):
            rec["sha256_uncompressed"] = sha256(data)
            rec["bytes_uncompressed"] = len(data)
        rec["detail"] = {k: v for k, v in d.items() if k not in PUBLIC_KEYS}
        rec["detail"].update({k: v for k, v in m.extra.items() if not isinstance(v, np.ndarray)})
        rec["detail"]["distinct_positions"] = int(len(np.unique(m.positions + 0.0, axis=0)))
        used = np.unique(T.ravel())
        rec["detail"]["distinct_referenced_positions"] = int(len(np.unique(m.positions[used] + 0.0, axis=0)))
        notes = list(m.notes)
        dependent = []
        poly = polygon_report(m)
        if poly is not None:
            rec["polygons"] = poly
            if poly["face_sizes"].keys() - {"3"}:
                # Compare with two other triangulations of the same polygons.
                alts = {}
                for mode in ALT_TRIANGULATIONS:
                    alts[mode] = diagnose(m.positions, triangulate(m, mode))
                # What the C++ reader could produce: fan for convex polygons,
                # some ear clipping for the others.
                for k in PUBLIC_KEYS:
                    if any(alts[mode][k] != d[k] for mode in ("hybrid", "hybrid_rot")):
                        dependent.append(k)
                rec["alternative_triangulations"] = {
                    mode: {k: alts[mode][k] for k in PUBLIC_KEYS if alts[mode][k] != d[k]} for mode in alts}
                if poly["polygons_nonconvex"] or poly["polygons_borderline"]:
                    # The C++ reader ear-clips what it finds non-convex: the
                    # geometric counts may then differ from a fan.
                    for k in ("degenerate_triangles", "duplicate_triangles", "area", "volume"):
                        if k not in dependent:
                            dependent.append(k)
                if poly["possible_diagonals_clashing_with_other_edges"]:
                    notes.append("%d possible polygon diagonals are also edges elsewhere: the topology counts may "
                                 "depend on the triangulation (see alternative_triangulations)"
                                 % poly["possible_diagonals_clashing_with_other_edges"])
                    if poly["polygons_nonconvex"] or poly["polygons_borderline"]:
                        for k in ("non_manifold_edges", "non_manifold_vertices", "consistently_oriented"):
                            if k not in dependent:
                                dependent.append(k)
        tol = {}
        if name.endswith((".gltf", ".glb")):
            # Positions are float32 times node matrices; the product's
            # rounding depends on the order of operations.
            ext = np.max(np.abs(m.positions))
            tol = {"bbox_abs": float(ext * 1e-12), "area_rel": 1e-9, "volume_rel": 1e-9}
            loc = m.extra["gltf_local_positions"]
            dl = diagnose(loc, T)
            for k in ("degenerate_triangles",):
                if dl[k] != d[k]:
                    dependent.append(k)
                    notes.append("%s differs before (%s) and after (%s) the node transforms" % (k, dl[k], d[k]))
            notes.append("glTF: default scene flattened with node matrices applied in float64")
        if tol:
            rec["tolerance"] = tol
        rec["triangulation_dependent"] = sorted(set(dependent), key=PUBLIC_KEYS.index)
        if trimesh is not None and name.rsplit(".", 1)[-1] in ("ply", "off") :
            try:
                tm = trimesh.load(path, process=False, force="mesh")
                rec["detail"]["trimesh_vertices"] = int(len(tm.vertices))
                rec["detail"]["trimesh_triangles"] = int(len(tm.faces))
            except Exception as ex:  # trimesh is only a cross-check
                notes.append("trimesh could not read it: %s" % ex)
        if notes:
            rec["notes"] = notes
        rec["detail"]["seconds"] = round(time.time() - t0, 2)
        result["meshes"][name] = rec
        print("%-32s T=%-8d bnd=%-5d nm=%-5d cc=%-5d closed=%s  (%.1fs)" % (
            name, rec["triangles"], rec["boundary_edges"], rec["non_manifold_edges"], rec["components"],
            rec["closed"], time.time() - t0), file=sys.stderr)
    with open(args.out, "w") as fh:
        json.dump(result, fh, indent=1, sort_keys=False)
        fh.write("\n")


if __name__ == "__main__":
    main()
