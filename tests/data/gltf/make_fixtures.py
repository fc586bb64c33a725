#!/usr/bin/env python3
"""Writes the small hand-designed glTF test files of tests/data/gltf/ and the
malformed glTF/GLB files of tests/data/bad/ (run from anywhere; standard
library only). The expected values the tests check are worked out by hand in
tests/unit/geom/io_gltf_draco_test.cpp, not by this script.

The .drc fixtures were made once with a throw-away program linking libgeom
and Draco, not by this script:
  bad_drc_truncated.drc    the first 400 of the 554 bytes that
                           write_mesh(primitives.gltf -> .drc, default options) gave
  bad_drc_random_bytes.drc 512 bytes of std::mt19937(20240611), low byte of each draw
  bad_drc_point_cloud.drc  4 points encoded by draco::Encoder::EncodePointCloudToBuffer
  bad_drc_empty.drc        zero bytes
"""
import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "..", "bad")

FLOAT, UBYTE, USHORT, UINT = 5126, 5121, 5123, 5125


class Buf:
    """One binary buffer built from aligned views."""

    def __init__(self):
        self.data = b""
        self.views = []

    def view(self, payload, target=None):
        while len(self.data) % 4:
            self.data += b"\0"
        v = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if target:
            v["target"] = target
        self.data += payload
        self.views.append(v)
        return len(self.views) - 1


def f32(*vals):
    return struct.pack("<%df" % len(vals), *vals)


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()


def write_json(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def glb(doc, bin_data):
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    bin_data += b"\0" * (-len(bin_data) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_data)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(js)) + b"JSON" + js +
            struct.pack("<I", len(bin_data)) + b"BIN\0" + bin_data)


def triangle_doc(buf_uri_or_none, positions=((0, 0, 0), (1, 0, 0), (0, 1, 0)), indices=None):
    """A one-triangle document; returns (doc, bin)."""
    b = Buf()
    pos = b.view(f32(*[c for p in positions for c in p]), 34962)
    acc = [{"bufferView": pos, "componentType": FLOAT, "count": len(positions), "type": "VEC3",
            "min": [min(p[i] for p in positions) for i in range(3)],
            "max": [max(p[i] for p in positions) for i in range(3)]}]
    prim = {"attributes": {"POSITION": 0}}
    if indices is not None:
        iv = b.view(struct.pack("<%dI" % len(indices), *indices), 34963)
        acc.append({"bufferView": iv, "componentType": UINT, "count": len(indices), "type": "SCALAR"})
        prim["indices"] = 1
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [prim]}], "accessors": acc, "bufferViews": b.views,
           "buffers": [{"byteLength": len(b.data)}]}
    if buf_uri_or_none is not None:
        doc["buffers"][0]["uri"] = buf_uri_or_none
    return doc, b.data


def transform_gltf():
    # One triangle with normals, instanced by a TRS node (through a child
    # with a matrix) and by a mirroring node; node 3 is outside the default scene.
    b = Buf()
    pos = b.view(f32(0, 0, 0, 1, 0, 0, 0, 1, 0), 34962)
    nrm = b.view(f32(0, 0, 1, 0.6, 0.8, 0, 0, 0, 1), 34962)
    idx = b.view(struct.pack("<3H", 0, 1, 2), 34963)
    s = math.sqrt(0.5)
    doc = {
        "asset": {"version": "2.0", "generator": "hand-written (make_fixtures.py)"},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}, {"nodes": [3]}],
        "nodes": [
            {"name": "trs", "translation": [10, 20, 30], "rotation": [0, 0, s, s], "scale": [2, 3, 4],
             "children": [1]},
            {"name": "matrix_child", "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1], "mesh": 0},
            {"name": "mirror", "scale": [-1, 1, 1], "mesh": 0},
            {"name": "not_in_default_scene", "translation": [100, 0, 0], "mesh": 0},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "accessors": [
            {"bufferView": pos, "componentType": FLOAT, "count": 3, "type": "VEC3", "min": [0, 0, 0],
             "max": [1, 1, 0]},
            {"bufferView": nrm, "componentType": FLOAT, "count": 3, "type": "VEC3"},
            {"bufferView": idx, "componentType": USHORT, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.data), "uri": data_uri(b.data)}],
    }
    write_json(os.path.join(HERE, "transform.gltf"), doc)


def primitives_gltf():
    b = Buf()
    va = b.view(f32(0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0), 34962)              # acc 0: square
    strip = b.view(bytes([0, 1, 2, 3]), 34963)                              # acc 1
    fan = b.view(bytes([0, 1, 3, 2]), 34963)                                # acc 2
    vb = b.view(f32(5, 0, 0, 6, 0, 0, 5, 1, 0), 34962)                      # acc 3
    cb = b.view(bytes([255, 0, 51, 0, 0, 255, 0, 0, 0, 0, 255, 0]), 34962)  # acc 4: ubyte vec3, stride 4
    b.views[cb]["byteStride"] = 4
    vc = b.view(f32(7, 0, 0, 8, 0, 0, 7, 1, 0), 34962)                      # acc 5
    cc = b.view(struct.pack("<12H", 65535, 0, 32768, 65535, 0, 65535, 0, 65535, 0, 0, 65535, 0), 34962)  # acc 6
    tc = b.view(f32(0.25, 0.75, 0.5, 0.5, 1.0, 0.0), 34962)                 # acc 7
    ic = b.view(struct.pack("<3I", 2, 1, 0), 34963)                         # acc 8
    vd = b.view(f32(10, 0, 0, 11, 0, 0, 10, 1, 0), 34962)                   # acc 9 (sparse)
    sp_i = b.view(bytes([1, 0, 0, 0]))
    sp_v = b.view(f32(12, 0, 0))
    acc = [
        {"bufferView": va, "componentType": FLOAT, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": strip, "componentType": UBYTE, "count": 4, "type": "SCALAR"},
        {"bufferView": fan, "componentType": UBYTE, "count": 4, "type": "SCALAR"},
        {"bufferView": vb, "componentType": FLOAT, "count": 3, "type": "VEC3", "min": [5, 0, 0], "max": [6, 1, 0]},
        {"bufferView": cb, "componentType": UBYTE, "normalized": True, "count": 3, "type": "VEC3"},
        {"bufferView": vc, "componentType": FLOAT, "count": 3, "type": "VEC3", "min": [7, 0, 0], "max": [8, 1, 0]},
        {"bufferView": cc, "componentType": USHORT, "normalized": True, "count": 3, "type": "VEC4"},
        {"bufferView": tc, "componentType": FLOAT, "count": 3, "type": "VEC2"},
        {"bufferView": ic, "componentType": UINT, "count": 3, "type": "SCALAR"},
        {"bufferView": vd, "componentType": FLOAT, "count": 3, "type": "VEC3", "min": [10, 0, 0], "max": [12, 1, 0],
         "sparse": {"count": 1, "indices": {"bufferView": sp_i, "componentType": UBYTE},
                    "values": {"bufferView": sp_v}}},
    ]
    prims = [
        {"attributes": {"POSITION": 0}, "indices": 1, "mode": 5},                       # strip
        {"attributes": {"POSITION": 0}, "indices": 2, "mode": 6},                       # fan
        {"attributes": {"POSITION": 0}, "mode": 0},                                     # points: skipped
        {"attributes": {"POSITION": 0}, "indices": 1, "mode": 1},                       # lines: skipped
        {"attributes": {"POSITION": 3, "COLOR_0": 4}, "material": 0},                   # non-indexed
        {"attributes": {"POSITION": 5, "COLOR_0": 6, "TEXCOORD_0": 7}, "indices": 8, "material": 1},
        {"attributes": {"POSITION": 9}},                                                # sparse positions
    ]
    doc = {
        "asset": {"version": "2.0", "generator": "hand-written (make_fixtures.py)"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": prims}],
        "materials": [
            {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}},
            {"name": "bark", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 0.125, 1],
                                                      "baseColorTexture": {"index": 0}}},
        ],
        "textures": [{"source": 0}],
        "images": [{"uri": "textures/my%20bark.png"}],
        "accessors": acc, "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.data), "uri": data_uri(b.data)}],
    }
    write_json(os.path.join(HERE, "primitives.gltf"), doc)


def external_gltf():
    os.makedirs(os.path.join(HERE, "external"), exist_ok=True)
    doc, data = triangle_doc("tri.bin", positions=((0, 0, 0), (2, 0, 0), (0, 2, 0)), indices=[0, 1, 2])
    with open(os.path.join(HERE, "external", "tri.bin"), "wb") as f:
        f.write(data)
    write_json(os.path.join(HERE, "external", "tri.gltf"), doc)


def bad_files():
    doc, data = triangle_doc(None, indices=[0, 1, 2])
    good = glb(doc, data)
    with open(os.path.join(BAD, "bad_glb_truncated.glb"), "wb") as f:
        f.write(good[: len(good) - 24])  # the header's length now exceeds the bytes present
    with open(os.path.join(BAD, "bad_glb_wrong_magic.glb"), "wb") as f:
        f.write(b"glTX" + good[4:])
    with open(os.path.join(BAD, "bad_gltf_json_garbage.gltf"), "w") as f:
        f.write('{"asset": {"version": "2.0"}, "meshes": [ {"primitives": [ ,,, }\n')

    doc, data = triangle_doc(None, indices=[0, 1, 2])
    doc["buffers"][0]["uri"] = data_uri(data)
    doc["accessors"][0]["count"] = 100  # 1200 bytes from a 36-byte bufferView
    write_json(os.path.join(BAD, "bad_gltf_accessor_beyond_buffer.gltf"), doc)

    doc, data = triangle_doc(None, indices=[0, 1, 2])
    doc["buffers"][0]["uri"] = data_uri(data)
    doc["bufferViews"][0]["byteLength"] = 400  # the buffer has 48 bytes
    write_json(os.path.join(BAD, "bad_gltf_bufferview_beyond_buffer.gltf"), doc)

    doc, data = triangle_doc(None, indices=[0, 1, 7])
    doc["buffers"][0]["uri"] = data_uri(data)
    write_json(os.path.join(BAD, "bad_gltf_index_out_of_range.gltf"), doc)

    doc, data = triangle_doc(None, indices=[0, 1, 2])
    data = data[:16] + struct.pack("<I", 0x7FC00000) + data[20:]  # y of vertex 1 = NaN
    doc["buffers"][0]["uri"] = data_uri(data)
    write_json(os.path.join(BAD, "bad_gltf_nan_position.gltf"), doc)

    doc, data = triangle_doc(None, indices=[0, 1, 2])
    doc["buffers"][0]["uri"] = data_uri(data)
    doc["nodes"] = [{"children": [1]}, {"mesh": 0, "children": [0]}]
    write_json(os.path.join(BAD, "bad_gltf_node_cycle.gltf"), doc)

    doc, data = triangle_doc("bad_gltf_missing_buffer.bin", indices=[0, 1, 2])
    write_json(os.path.join(BAD, "bad_gltf_missing_buffer.gltf"), doc)

    doc, data = triangle_doc(None)
    doc["buffers"][0]["uri"] = data_uri(data)
    doc["meshes"][0]["primitives"][0]["mode"] = 0  # points only: no triangle
    write_json(os.path.join(BAD, "bad_gltf_points_only.gltf"), doc)


if __name__ == "__main__":
    transform_gltf()
    primitives_gltf()
    external_gltf()
    bad_files()
