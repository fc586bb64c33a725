#!/usr/bin/env bash
# Bitmask visibility sampling with the extensions of thesis ch. 12 §4-5 on a
# real closed mesh (spot): a neon-like light (two thin tubes, given as a mask
# image) with two colours (a texture), decorrelated per receiver texel, the
# coloured soft shadow as a PNG, the unblocked rays between the patches as a
# PLY of line segments (visibility editing), and `check visibility` of the
# same configuration against Embree (exit 3 on any pair where we are wrong).
source "$(dirname "$0")/lib/common.bash"

# Mask: two horizontal tubes; texture: warm left half, cold right half (8-bit PNGs, written here).
"$PY" - "$OUT" <<'PY'
import struct, sys, zlib
def png(path, w, h, rgb):
    raw = b"".join(b"\0" + bytes(v for x in range(w) for v in rgb(x, y)) for y in range(h))
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
tube = lambda y: 6 <= y < 10 or 22 <= y < 26
png(sys.argv[1] + "/neon.png", 32, 32, lambda x, y: (255, 255, 255) if tube(y) else (0, 0, 0))
png(sys.argv[1] + "/colours.png", 32, 32, lambda x, y: (255, 160, 60) if x < 16 else (60, 120, 255))
PY

MESH="$DATA/cad/spot.obj"   # 5,856 triangles, closed
PATCHES=(--source -0.65 -0.55 2 1.3 0 0 0 1.1 0 --receiver -1.5 -1.5 -1.5 3 0 0 0 3 0)
$V visibility "$MESH" "${PATCHES[@]}" --receiver-res 64 64 --samples 1024 --source-mask "$OUT/neon.png" \
  --source-texture "$OUT/colours.png" --decorrelate --bound hull-one-sided --backface-culling on \
  --out-shadow "$OUT/shadow_rgb.png" --out-rays "$OUT/rays.ply" --max-rays 5000 --json > "$OUT/report.json"
"$PY" - "$OUT" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/report.json"))
kept, total = d["source_mask"]["kept"], d["source_mask"]["pattern_samples"]
# The tubes cover rows 6-9 and 22-25 of 32: a quarter of the 32 x 32 grid samples.
assert (kept, total) == (256, 1024), (kept, total)
print("samples on the tubes:", kept, "of", total, "| colour groups:", [(g["color"], g["samples"]) for g in d["color_groups"]])
header = open(sys.argv[1] + "/rays.ply", "rb").read(400).decode("ascii", "replace")
edges = int(header.split("element edge ")[1].split()[0])
assert edges == d["rays_written"] == min(5000, d["unblocked_rays"]), (edges, d["rays_written"], d["unblocked_rays"])
print("unblocked rays:", d["unblocked_rays"], "| written to rays.ply:", edges)
PY
$V check visibility "$MESH" "${PATCHES[@]}" --receiver-res 24 24 --samples 64 --source-mask "$OUT/neon.png" --decorrelate
ls -l "$OUT"
