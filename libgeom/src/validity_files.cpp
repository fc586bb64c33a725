// The text files of the validity regions: 2D polygon viewcells ("x y" per
// line) and simplification mappings ("M then S" per line), read with the
// tokenizer of the mesh formats.
#include <cmath>

#include "geom/validity.h"
#include "internal/text_scanner.h"

namespace geom {
namespace {

// Every non-empty line as exactly `n` finite numbers; `what` names them in messages.
template <class Row>
Status for_each_row(const std::string& text, const std::string& path, size_t n, const char* what, Row&& row) {
  detail::TextScanner sc(text, path);
  std::vector<double> v(n);
  while (sc.next_line('#')) {
    size_t k = 0;
    std::string_view tok;
    while (sc.next_token(tok)) {
      if (k == n) return sc.error("expected " + std::to_string(n) + " numbers (" + what + "), got more");
      if (!detail::TextScanner::to_double(tok, v[k]))
        return sc.error("expected " + std::to_string(n) + " numbers (" + what + "), got " + detail::quoted(tok));
      if (!std::isfinite(v[k])) return sc.error("non-finite coordinate " + detail::quoted(tok));
      ++k;
    }
    if (k != n) return sc.error("expected " + std::to_string(n) + " numbers (" + what + "), got " + std::to_string(k));
    row(v, sc.line_number());
  }
  return Status::ok();
}

template <class V>
Result<PointPairs<V>> parse_pairs(const std::string& text, const std::string& path) {
  constexpr size_t d = std::tuple_size_v<V>;
  PointPairs<V> out;
  VISCELL_RETURN_IF_ERROR(for_each_row(text, path, 2 * d, "M then S", [&](const std::vector<double>& v, int64_t line) {
    V m, s;
    for (size_t i = 0; i < d; ++i) m[i] = v[i], s[i] = v[d + i];
    out.m.push_back(m);
    out.s.push_back(s);
    out.lines.push_back(line);
  }));
  return out;
}

}  // namespace

Result<Viewcell2> parse_viewcell2(const std::string& text, const std::string& path) {
  std::vector<Vec2d> poly;
  int64_t last = 0;
  VISCELL_RETURN_IF_ERROR(for_each_row(text, path, 2, "x y", [&](const std::vector<double>& v, int64_t line) {
    poly.push_back({v[0], v[1]});
    last = line;
  }));
  if (poly.size() < 3) return bad_input("a polygon viewcell needs at least 3 vertices", FileLoc{path, last, -1});
  return Viewcell2::polygon(std::move(poly));
}

Result<PointPairs<Vec2d>> parse_point_pairs2(const std::string& text, const std::string& path) {
  return parse_pairs<Vec2d>(text, path);
}
Result<PointPairs<Vec3d>> parse_point_pairs3(const std::string& text, const std::string& path) {
  return parse_pairs<Vec3d>(text, path);
}

}  // namespace geom
