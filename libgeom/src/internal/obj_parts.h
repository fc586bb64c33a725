#pragma once
// What an OBJ parser reads before the attributes are distributed: both OBJ
// readers (the parallel fast path and the line-by-line one) fill it, and
// finish_obj (io_obj.cpp) turns it into the Mesh.

#include <optional>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/mesh.h"

namespace geom::detail {

struct ObjCorner {
  int64_t v, vt, vn;  // resolved 0-based, -1 = absent
};

struct ObjParts {
  Mesh m;  ///< positions, triangles (indices checked), triangle_materials, materials (names only)
  std::vector<std::string> mtllibs;  ///< every `mtllib` statement, in file order
  std::vector<Vec2d> vts;
  std::vector<Vec3d> vns;
  std::vector<Vec4f> vcolors;  ///< one per position when any_color (the line reader: always)
  bool any_color = false, any_material = false;
  std::vector<ObjCorner> corners;  ///< 3 per triangle when a corner has a vt or vn, else empty
  bool has_vt = false, has_vn = false;
  int64_t lines = 0, points = 0, first_skipped = 0;  ///< `l` / `p` elements and the first one's line
};

/// The parallel reader: the file cut at line breaks into chunks parsed on
/// threads (fast_float), then joined (prefix sums of the element counts
/// resolve relative indices; materials are numbered in order of first use).
/// Gives up (nullopt) on anything out of its way — a continuation line, a
/// malformed or out-of-range value, bytes that are not UTF-8 — so that the
/// line-by-line reader reads the file again and says what is wrong where.
/// When it succeeds the parts are identical to the line-by-line reader's.
/// `chunk_bytes`: the chunk size aimed at (tests cut small files into many).
std::optional<ObjParts> parse_obj_fast(std::string_view bytes, size_t chunk_bytes = size_t(1) << 20);
/// The line-by-line reader's parts (the reference the fast path is tested against).
Result<ObjParts> parse_obj_parts_by_lines(std::string_view bytes, const std::string& path);

}  // namespace geom::detail
