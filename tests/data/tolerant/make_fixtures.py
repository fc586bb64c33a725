#!/usr/bin/env python3
"""Writes the small files of tests/data/tolerant/: what real exporters write
that bends a format's rules (issue 13). Made for these tests by this script,
standard library only; no file comes from elsewhere. Every file holds the unit
square z = 0 as two triangles (0,0) (1,0) (1,1) (0,1) unless it says
otherwise, so that the tests check the geometry, not only that reading works.
tests/unit/geom/io_tolerant_test.cpp checks each one and its warning.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
SQUARE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
TRIS = [(0, 1, 2), (0, 2, 3)]


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def ply_ascii(eol):
    lines = ["ply", "format ascii 1.0", "element vertex 4", "property float x", "property float y",
             "property float z", "element face 2", "property list uchar int vertex_indices", "end_header"]
    lines += ["%g %g %g" % p for p in SQUARE] + ["3 %d %d %d" % t for t in TRIS]
    return eol.join(lines) + eol


def ply_binary_cr_header():
    # A CAD exporter's habit: header lines ending in CR alone, binary data after "end_header\r".
    header = "\r".join(["ply", "format binary_little_endian 1.0", "comment made by make_fixtures.py",
                        "element vertex 4", "property float x", "property float y", "property float z",
                        "element face 2", "property list uchar int vertex_indices", "end_header"]) + "\r"
    body = b"".join(struct.pack("<3f", *p) for p in SQUARE)
    # 0x0d (CR) and 0x0a (LF) bytes inside the binary body must stay as they are.
    body += b"".join(struct.pack("<B3i", 3, *t) for t in TRIS)
    return header.encode() + body


def ply_extra():
    # Extra elements before and after, extra vertex properties, a ushort list count, uint indices.
    return "\n".join([
        "ply", "format ascii 1.0", "element material 1", "property uchar red",
        "element vertex 4", "property float x", "property double quality", "property float y", "property float z",
        "element face 2", "property list ushort uint vertex_indices", "property uchar flags",
        "element edge 1", "property int vertex1", "property int vertex2", "end_header",
        "255",
        "0 9 0 0", "1 9 0 0", "1 9 1 0", "0 9 1 0",
        "3 0 1 2 7", "3 0 2 3 7",
        "0 1", ""])


def obj_tolerant():
    # Continued lines, relative indices, a quad, polylines and points, a material no MTL defines.
    return ("v 0 0 0\nv 1 0 \\\n 0\nv 1 1 0\nv 0 1 0\n"
            "usemtl nowhere\n"
            "f -4 -3 \\\n  -2\nf 1 3 4\n"
            "l 1 2 3\np 4\n")


def stl_binary(header, tris, attrs=None, trailing=b""):
    out = header.ljust(80, b" ")[:80] + struct.pack("<I", len(tris))
    for n, t in enumerate(tris):
        out += struct.pack("<3f", 0, 0, 1)
        for p in t:
            out += struct.pack("<3f", *p)
        out += struct.pack("<H", attrs[n] if attrs else 0)
    return out + trailing


SQUARE_TRIS = [[SQUARE[i] for i in t] for t in TRIS]


def off_variant(keyword, extra):
    # `extra(i)` gives the fields after x y z of vertex i for this variant.
    lines = [keyword, "# comment after the keyword", "4 2 0   # counts, then a comment"]
    for i, p in enumerate(SQUARE):
        lines.append(" ".join(["%g" % c for c in p] + extra(i)))
        if i == 1:
            lines.append("# a comment between vertices")
    lines += ["3 0 1 2", "3 0 2 3"]
    return "\n".join(lines) + "\n"


def main():
    write("ply_crlf.ply", ply_ascii("\r\n"))
    write("ply_cr_ascii.ply", ply_ascii("\r"))
    write("ply_cr_binary.ply", ply_binary_cr_header())
    write("ply_extra_elements.ply", ply_extra())
    write("obj_tolerant.obj", obj_tolerant())
    write("stl_trailing_bytes.stl", stl_binary(b"binary square", SQUARE_TRIS, trailing=b"\n\0\0"))
    write("stl_solid_header_binary.stl", stl_binary(b"solid square, but binary", SQUARE_TRIS))
    # VisCAM/SolidView: bit 15 = valid, red in 10-14: facet 0 pure red, facet 1 pure blue.
    write("stl_viscam_colors.stl", stl_binary(b"binary coloured square", SQUARE_TRIS,
                                              attrs=[0x8000 | (31 << 10), 0x8000 | 31]))
    # Materialise Magics: "COLOR=" in the header, bit 15 clear = valid, red in bits 0-4: facet 0 red,
    # facet 1 without colour (bit 15 set).
    write("stl_materialise_colors.stl", stl_binary(b"COLOR=\x80\x80\x80\xff MATERIAL=", SQUARE_TRIS,
                                                   attrs=[31, 0x8000]))
    write("off_coff.off", off_variant("COFF", lambda i: ["255", "0", "0", "255"]))
    write("off_noff.off", off_variant("NOFF", lambda i: ["0", "0", "1"]))
    write("off_stoff.off", off_variant("STOFF", lambda i: ["%g" % SQUARE[i][0], "%g" % SQUARE[i][1]]))
    write("off_4off.off", off_variant("4OFF", lambda i: ["1"]))
    write("off_noff_dim.off", off_variant("nOFF\n3", lambda i: []))


if __name__ == "__main__":
    main()
