#!/usr/bin/env python3
"""Makes the reference files of tests/unit/vis/image_io_test.cpp.

Run from anywhere: python3 tests/data/images/make_reference.py
The .npy references come from numpy itself; the EXR and PNG references are
assembled byte by byte from the format specifications with struct and zlib
only (no OpenEXR / libpng), so the C++ readers are checked against an
independent writer. The malformed inputs go to tests/data/bad/.
"""
import os
import struct
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "..", "bad")


def put(folder, name, data):
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


# ---------------------------------------------------------------- .npy (numpy)
np.save(os.path.join(HERE, "ref_u1_2x3.npy"), (np.arange(6, dtype=np.uint8) * 40).reshape(2, 3))
np.save(os.path.join(HERE, "ref_f4_be.npy"), np.array([1.5, -2.25, 0.1, 3.4028235e38], dtype=">f4"))
np.save(os.path.join(HERE, "ref_b1.npy"), np.array([True, False, False, True]))
np.save(os.path.join(HERE, "ref_u4_4d.npy"),
        ((np.arange(12, dtype=np.uint64) * 400000009 + 7) % 2**32).astype("<u4").reshape(2, 1, 3, 2))
with open(os.path.join(HERE, "ref_u8_v2.npy"), "wb") as f:
    np.lib.format.write_array(
        f, np.array([[0, 1], [2**63, 2**64 - 1], [12345678901234567890, 42]], dtype="<u8"), version=(2, 0))
with open(os.path.join(HERE, "ref_f8_v3_0d.npy"), "wb") as f:
    np.lib.format.write_array(f, np.array(np.pi, dtype="<f8"), version=(3, 0))


# ---------------------------------------------------------------- EXR by hand
def exr_attr(name, type_name, value):
    return name.encode() + b"\0" + type_name.encode() + b"\0" + struct.pack("<i", len(value)) + value


def exr_chlist(channels):  # [(name, pixel_type 0 UINT / 1 HALF / 2 FLOAT)], sorted by name
    out = b""
    for name, t in channels:
        out += name.encode() + b"\0" + struct.pack("<iB3xii", t, 0, 1, 1)
    return out + b"\0"


def exr_file(w, h, channels, rows, compression=0, window=None):
    """Uncompressed scanline file; rows[y] = bytes of scanline y (channels in order)."""
    x0, y0, x1, y1 = window or (0, 0, w - 1, h - 1)
    header = struct.pack("<ii", 20000630, 2)
    header += exr_attr("channels", "chlist", exr_chlist(channels))
    header += exr_attr("compression", "compression", bytes([compression]))
    header += exr_attr("dataWindow", "box2i", struct.pack("<4i", x0, y0, x1, y1))
    header += exr_attr("displayWindow", "box2i", struct.pack("<4i", x0, y0, x1, y1))
    header += exr_attr("lineOrder", "lineOrder", bytes([0]))
    header += exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
    header += exr_attr("screenWindowCenter", "v2f", struct.pack("<2f", 0.0, 0.0))
    header += exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
    header += b"\0"
    offset = len(header) + 8 * len(rows)
    table, chunks = b"", b""
    for y, r in enumerate(rows):
        table += struct.pack("<Q", offset + len(chunks))
        chunks += struct.pack("<ii", y0 + y, len(r)) + r
    return header + table + chunks


# 3x2 image; channels sorted by name: H (HALF), S0 (UINT), V (FLOAT).
H = [0.5, -1.0, 65504.0, 2.0**-24, 1.0 / 3.0, 0.0]
S0 = [0, 0xFFFFFFFF, 0x80000000, 1, 0xDEADBEEF, 0x12345678]
V = [0.0, 1.0, -2.5, 0.25, 1e30, -0.0]
rows = []
for y in range(2):
    sl = slice(3 * y, 3 * y + 3)
    rows.append(struct.pack("<3e", *H[sl]) + struct.pack("<3I", *S0[sl]) + struct.pack("<3f", *V[sl]))
ref_exr = exr_file(3, 2, [("H", 1), ("S0", 0), ("V", 2)], rows)
put(HERE, "ref_3x2_none.exr", ref_exr)

# A data window that does not start at the origin: (-1, 10)-(1, 11), FLOAT "Y" = 10 * row + column.
put(HERE, "ref_window_3x2.exr",
    exr_file(3, 2, [("Y", 2)], [struct.pack("<3f", 0.0, 1.0, 2.0), struct.pack("<3f", 10.0, 11.0, 12.0)],
             window=(-1, 10, 1, 11)))


def exr_tiled(w, h, tw, th, channels, value):
    """Uncompressed ONE_LEVEL tiled file; value(channel_index, x, y) -> packed sample bytes."""
    header = struct.pack("<ii", 20000630, 2 | 0x200)
    header += exr_attr("channels", "chlist", exr_chlist(channels))
    header += exr_attr("compression", "compression", bytes([0]))
    header += exr_attr("dataWindow", "box2i", struct.pack("<4i", 0, 0, w - 1, h - 1))
    header += exr_attr("displayWindow", "box2i", struct.pack("<4i", 0, 0, w - 1, h - 1))
    header += exr_attr("lineOrder", "lineOrder", bytes([0]))
    header += exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
    header += exr_attr("screenWindowCenter", "v2f", struct.pack("<2f", 0.0, 0.0))
    header += exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
    header += exr_attr("tiles", "tiledesc", struct.pack("<IIB", tw, th, 0))
    header += b"\0"
    tiles = [(tx, ty) for ty in range((h + th - 1) // th) for tx in range((w + tw - 1) // tw)]
    offset = len(header) + 8 * len(tiles)
    table, chunks = b"", b""
    for tx, ty in tiles:
        data = b""
        for y in range(ty * th, min(h, ty * th + th)):
            for c in range(len(channels)):
                for x in range(tx * tw, min(w, tx * tw + tw)):
                    data += value(c, x, y)
        table += struct.pack("<Q", offset + len(chunks))
        chunks += struct.pack("<5i", tx, ty, 0, 0, len(data)) + data
    return header + table + chunks


# 5x3 pixels in 2x2 tiles (partial tiles on the right and bottom); UINT "S0" = 100 * y + x.
put(HERE, "ref_tiled_5x3.exr", exr_tiled(5, 3, 2, 2, [("S0", 0)], lambda c, x, y: struct.pack("<I", 100 * y + x)))

# ---------------------------------------------------------------- PNG by hand
def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png_file(w, h, depth, color_type, raw_rows, extra=b""):
    ihdr = struct.pack(">IIBBBBB", w, h, depth, color_type, 0, 0, 0)
    raw = b"".join(b"\0" + r for r in raw_rows)  # filter type 0 on every row
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + extra +
            png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b""))


G16 = [0, 1, 256, 32768, 65534, 65535]  # 3x2, 16-bit grey
put(HERE, "ref_grey16_3x2.png",
    png_file(3, 2, 16, 0, [struct.pack(">3H", *G16[0:3]), struct.pack(">3H", *G16[3:6])]))
RGBA = [[10, 20, 30, 255, 0, 0, 0, 0], [255, 255, 255, 128, 1, 2, 3, 4]]  # 2x2, 8-bit RGBA
ref_rgba = png_file(2, 2, 8, 6, [bytes(r) for r in RGBA])
put(HERE, "ref_rgba8_2x2.png", ref_rgba)
# 2-bit palette of 3 colours, the second one half transparent; 4x1 pixels 0 1 2 1.
plte = png_chunk(b"PLTE", bytes([255, 0, 0, 0, 255, 0, 0, 0, 255]))
trns = png_chunk(b"tRNS", bytes([255, 128]))
put(HERE, "ref_palette2_4x1.png", png_file(4, 1, 2, 3, [bytes([0b00011001])], plte + trns))


# ---------------------------------------------------------------- malformed inputs
def npy_raw(header_dict, data=b"", magic=b"\x93NUMPY", version=b"\x01\x00"):
    h = header_dict.encode()
    h += b" " * ((64 - (10 + len(h) + 1) % 64) % 64) + b"\n"
    return magic + version + struct.pack("<H", len(h)) + h + data


put(BAD, "bad_npy_magic.npy", npy_raw("{'descr': '<u4', 'fortran_order': False, 'shape': (1,), }",
                                      b"\0\0\0\0", magic=b"\x93NUMPX"))
put(BAD, "bad_npy_truncated.npy", npy_raw("{'descr': '<u4', 'fortran_order': False, 'shape': (4,), }",
                                          b"\1" * 10))
put(BAD, "bad_npy_huge_shape.npy",
    npy_raw("{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000, 100000), }"))
np.save(os.path.join(BAD, "bad_npy_fortran.npy"), np.asfortranarray(np.zeros((2, 3), dtype="<f4")))
np.save(os.path.join(BAD, "bad_npy_dtype.npy"), np.zeros(3, dtype="<c8"))
put(BAD, "bad_npy_header.npy", npy_raw("{'descr': '<u4', 'fortran_order': False}", b"\0" * 4))

put(BAD, "bad_exr_magic.exr", b"\x76\x2f\x31\x02" + ref_exr[4:])
put(BAD, "bad_exr_truncated.exr", ref_exr[:len(ref_exr) - 20])
# A 100000x100000 claim with the header only: the offset table and chunks are missing.
huge = exr_file(1, 1, [("S0", 0)], [], window=(0, 0, 99999, 99999))
put(BAD, "bad_exr_huge.exr", huge)
# ZIP, 100000x16 pixels: one chunk, so the offset table fits, but 6.4 MB cannot inflate from 300 bytes.
put(BAD, "bad_exr_zip_claim.exr",
    exr_file(1, 1, [("S0", 0)], [struct.pack("<I", 0)], compression=3, window=(0, 0, 99999, 15)))
attr = bytearray(ref_exr)
at = attr.index(b"pixelAspectRatio\0float\0") + len(b"pixelAspectRatio\0float\0")
attr[at:at + 4] = struct.pack("<i", 2**31 - 1)
put(BAD, "bad_exr_attr_size.exr", bytes(attr))

put(BAD, "bad_png_signature.png", b"\x89PNX\r\n\x1a\n" + ref_rgba[8:])
idat = ref_rgba.index(b"IDAT")
put(BAD, "bad_png_truncated.png", ref_rgba[:idat + 10])
# IHDR claims 100000x100000 grey pixels; the IDAT inflates to 1000 bytes.
put(BAD, "bad_png_huge.png",
    b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", 100000, 100000, 8, 0, 0, 0, 0)) +
    png_chunk(b"IDAT", zlib.compress(b"\0" * 1000)) + png_chunk(b"IEND", b""))
crc = bytearray(ref_rgba)
crc[8 + 8 + 13] ^= 0xFF  # first byte of the IHDR CRC
put(BAD, "bad_png_crc.png", bytes(crc))

put(BAD, "bad_binvox_magic.binvox", b"#voxbin 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n\x00\x08")
put(BAD, "bad_binvox_overflow.binvox", b"#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n\x00\x05\x01\x04")
put(BAD, "bad_binvox_truncated.binvox", b"#binvox 1\ndim 4 4 4\ntranslate 0 0 0\nscale 1\ndata\n\x00\x0a\x01\x05")
put(BAD, "bad_binvox_value.binvox", b"#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n\x07\x08")
