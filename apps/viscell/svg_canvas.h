#pragma once
// SVG drawings of 2D results (validity regions, penumbra regions): a canvas
// with one scale for both axes (circles and ellipses stay exact), y upwards
// as in the thesis' figures, and the shapes those drawings need.

#include <sstream>
#include <string>
#include <vector>

#include "geom/mesh.h"

namespace cli {

/// How a shape is painted: SvgStyle().fill("#1f77b4", 0.25).stroke("black", 2).
struct SvgStyle {
  std::string fill_color = "none";
  double fill_opacity = 1;
  std::string stroke_color = "none";
  double stroke_width = 1;
  double stroke_opacity = 1;
  std::string dash;  ///< stroke-dasharray, e.g. "4 3"; empty: solid

  SvgStyle& fill(std::string color, double opacity = 1) {
    fill_color = std::move(color), fill_opacity = opacity;
    return *this;
  }
  SvgStyle& stroke(std::string color, double width = 1, double opacity = 1) {
    stroke_color = std::move(color), stroke_width = width, stroke_opacity = opacity;
    return *this;
  }
  SvgStyle& dashed(std::string pattern) {
    dash = std::move(pattern);
    return *this;
  }
};

/// The colour of series i (matplotlib's tab10 cycle).
const char* series_color(size_t i);

class SvgCanvas {
 public:
  /// The world box [x0, x1] × [y0, y1], grown by `margin` times its larger
  /// side on every side, drawn `width` pixels wide (less when that would make
  /// it taller than `max_height`). An empty or flat box is widened.
  SvgCanvas(double x0, double y0, double x1, double y1, double width = 800, double max_height = 4000,
            double margin = 0.05);

  /// Pixel coordinates of a world point; pixels per world unit.
  double px(double x) const { return (x - x0_) * scale_; }
  double py(double y) const { return (y1_ - y) * scale_; }
  double scale() const { return scale_; }

  void polygon(const std::vector<geom::Vec2d>& points, const SvgStyle& style);
  void line(const geom::Vec2d& a, const geom::Vec2d& b, const SvgStyle& style);
  /// A circle / square of a size in pixels (markers).
  void dot(const geom::Vec2d& c, double radius_px, const std::string& fill);
  void square(const geom::Vec2d& c, double half_side_px, const std::string& fill);
  /// The ellipse c + cos t · a1 + sin t · a2.
  void ellipse(const geom::Vec2d& c, const geom::Vec2d& a1, const geom::Vec2d& a2, const SvgStyle& style);

  /// A closed path: path_start(), then lines and elliptic arcs, then path_close().
  void path_start(const geom::Vec2d& p);
  void path_line(const geom::Vec2d& p);
  /// An arc of the ellipse with axes a1, a2 from the current point to `to`
  /// (at most a quarter turn, so SVG's large-arc and sweep flags stay 0).
  void path_arc(const geom::Vec2d& a1, const geom::Vec2d& a2, const geom::Vec2d& to);
  void path_close(const SvgStyle& style);

  void begin_group(const std::string& id);
  void end_group();

  /// The finished document.
  std::string str() const;

 private:
  std::string style_attributes(const SvgStyle& s) const;
  double x0_, y1_, scale_, width_, height_;
  std::ostringstream body_;
  std::ostringstream path_;
};

}  // namespace cli
