// The SVG canvas of the commands' drawings.
#include "svg_canvas.h"

#include <algorithm>
#include <cmath>

#include "geom/vec.h"

namespace cli {

const char* series_color(size_t i) {
  static const char* kTab10[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                 "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return kTab10[i % 10];
}

SvgCanvas::SvgCanvas(double x0, double y0, double x1, double y1, double width, double max_height, double margin) {
  if (!(x0 <= x1) || !(y0 <= y1)) x0 = y0 = 0, x1 = y1 = 1;
  const double side = std::max({x1 - x0, y1 - y0, 1e-300});
  const double pad = margin * side;
  x0 -= pad, x1 += pad, y0 -= pad, y1 += pad;
  x0_ = x0, y1_ = y1;
  scale_ = width / std::max(x1 - x0, 1e-300);
  if ((y1 - y0) * scale_ > max_height) scale_ = max_height / (y1 - y0);
  width_ = (x1 - x0) * scale_;
  height_ = (y1 - y0) * scale_;
  body_.precision(9);
  path_.precision(9);
}

std::string SvgCanvas::style_attributes(const SvgStyle& s) const {
  std::ostringstream o;
  o.precision(9);
  o << "fill=\"" << s.fill_color << "\"";
  if (s.fill_color != "none" && s.fill_opacity != 1) o << " fill-opacity=\"" << s.fill_opacity << "\"";
  o << " stroke=\"" << s.stroke_color << "\"";
  if (s.stroke_color != "none") {
    o << " stroke-width=\"" << s.stroke_width << "\"";
    if (s.stroke_opacity != 1) o << " stroke-opacity=\"" << s.stroke_opacity << "\"";
    if (!s.dash.empty()) o << " stroke-dasharray=\"" << s.dash << "\"";
  }
  return o.str();
}

void SvgCanvas::polygon(const std::vector<geom::Vec2d>& points, const SvgStyle& style) {
  body_ << "<polygon " << style_attributes(style) << " points=\"";
  for (const geom::Vec2d& p : points) body_ << px(p[0]) << "," << py(p[1]) << " ";
  body_ << "\"/>\n";
}

void SvgCanvas::line(const geom::Vec2d& a, const geom::Vec2d& b, const SvgStyle& style) {
  body_ << "<line x1=\"" << px(a[0]) << "\" y1=\"" << py(a[1]) << "\" x2=\"" << px(b[0]) << "\" y2=\"" << py(b[1])
        << "\" " << style_attributes(style) << "/>\n";
}

void SvgCanvas::dot(const geom::Vec2d& c, double radius_px, const std::string& fill) {
  body_ << "<circle cx=\"" << px(c[0]) << "\" cy=\"" << py(c[1]) << "\" r=\"" << radius_px << "\" fill=\"" << fill
        << "\"/>\n";
}

void SvgCanvas::square(const geom::Vec2d& c, double half_side_px, const std::string& fill) {
  body_ << "<rect x=\"" << px(c[0]) - half_side_px << "\" y=\"" << py(c[1]) - half_side_px << "\" width=\""
        << 2 * half_side_px << "\" height=\"" << 2 * half_side_px << "\" fill=\"" << fill << "\"/>\n";
}

namespace {
// SVG's (rx, ry, rotation in degrees) of the ellipse with axes a1, a2 on a
// canvas whose y runs downwards.
struct Radii {
  double rx, ry, rot;
};
Radii radii(const geom::Vec2d& a1, const geom::Vec2d& a2, double scale) {
  return {geom::norm(a1) * scale, geom::norm(a2) * scale, geom::rad_to_deg(-std::atan2(a1[1], a1[0]))};
}
}  // namespace

void SvgCanvas::ellipse(const geom::Vec2d& c, const geom::Vec2d& a1, const geom::Vec2d& a2, const SvgStyle& style) {
  const Radii r = radii(a1, a2, scale_);
  body_ << "<ellipse cx=\"" << px(c[0]) << "\" cy=\"" << py(c[1]) << "\" rx=\"" << r.rx << "\" ry=\"" << r.ry
        << "\" transform=\"rotate(" << r.rot << " " << px(c[0]) << " " << py(c[1]) << ")\" " << style_attributes(style)
        << "/>\n";
}

void SvgCanvas::path_start(const geom::Vec2d& p) {
  path_.str("");
  path_ << "M " << px(p[0]) << " " << py(p[1]) << " ";
}
void SvgCanvas::path_line(const geom::Vec2d& p) { path_ << "L " << px(p[0]) << " " << py(p[1]) << " "; }
void SvgCanvas::path_arc(const geom::Vec2d& a1, const geom::Vec2d& a2, const geom::Vec2d& to) {
  const Radii r = radii(a1, a2, scale_);
  path_ << "A " << r.rx << " " << r.ry << " " << r.rot << " 0 0 " << px(to[0]) << " " << py(to[1]) << " ";
}
void SvgCanvas::path_close(const SvgStyle& style) {
  body_ << "<path " << style_attributes(style) << " d=\"" << path_.str() << "Z\"/>\n";
  path_.str("");
}

void SvgCanvas::begin_group(const std::string& id) { body_ << "<g id=\"" << id << "\">\n"; }
void SvgCanvas::end_group() { body_ << "</g>\n"; }

std::string SvgCanvas::str() const {
  std::ostringstream o;
  o.precision(9);
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_
    << "\" height=\"" << height_ << "\" viewBox=\"0 0 " << width_ << " " << height_ << "\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << body_.str() << "</svg>\n";
  return o.str();
}

}  // namespace cli
