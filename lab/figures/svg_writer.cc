#include "lab/figures/svg_writer.h"

#include <cmath>
#include <cstdio>

namespace figures {
namespace {

void AddStyle(const ShapeStyle& s, SvgAttrs* attrs) {
  if (!s.css_class.empty()) attrs->emplace_back("class", s.css_class);
  attrs->emplace_back("stroke", s.stroke);
  if (s.stroke != "none") attrs->emplace_back("stroke-width", SvgNum(s.stroke_width_px));
  attrs->emplace_back("fill", s.fill);
  if (s.fill != "none" && s.opacity < 1.0) attrs->emplace_back("fill-opacity", SvgNum(s.opacity));
  if (!s.linecap.empty()) attrs->emplace_back("stroke-linecap", s.linecap);
  if (!s.dash.empty()) {
    attrs->emplace_back("stroke-dasharray", s.dash);
    if (s.dash_offset_px != 0.0)
      attrs->emplace_back("stroke-dashoffset", SvgNum(-s.dash_offset_px));
  }
}

std::string Points(const std::vector<Px>& points) {
  std::string out;
  for (const Px& p : points) {
    if (!out.empty()) out += ' ';
    out += SvgNum(p.x) + "," + SvgNum(p.y);
  }
  return out;
}

}  // namespace

ShapeStyle Stroked(const std::string& colour, double width_px, const std::string& css_class) {
  ShapeStyle s;
  s.stroke = colour;
  s.stroke_width_px = width_px;
  s.css_class = css_class;
  return s;
}

ShapeStyle Filled(const std::string& colour, double opacity, const std::string& css_class) {
  ShapeStyle s;
  s.fill = colour;
  s.opacity = opacity;
  s.css_class = css_class;
  return s;
}

std::string EscapeXml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string SvgNum(double value) {
  if (!std::isfinite(value)) return "0";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", value);
  std::string s = buf;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

SvgDocument::SvgDocument(double width_px, double height_px) {
  out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  const std::string w = SvgNum(width_px), h = SvgNum(height_px);
  Open("svg", {{"xmlns", "http://www.w3.org/2000/svg"},
               {"width", w},
               {"height", h},
               {"viewBox", "0 0 " + w + " " + h},
               {"font-family", "DejaVu Sans, Arial, Helvetica, sans-serif"}});
  Rect({0, 0}, width_px, height_px, Filled("#ffffff"));
}

void SvgDocument::Write(const std::string& tag, const SvgAttrs& attrs, bool empty) {
  out_ += std::string(open_.size() * 2, ' ') + "<" + tag;
  for (const auto& [name, value] : attrs) out_ += " " + name + "=\"" + EscapeXml(value) + "\"";
  out_ += empty ? "/>\n" : ">\n";
}

void SvgDocument::Open(const std::string& tag, const SvgAttrs& attrs) {
  Write(tag, attrs, false);
  open_.push_back(tag);
}

void SvgDocument::Close() {
  if (open_.size() <= 1) return;
  const std::string tag = open_.back();
  open_.pop_back();
  out_ += std::string(open_.size() * 2, ' ') + "</" + tag + ">\n";
}

void SvgDocument::Empty(const std::string& tag, const SvgAttrs& attrs) { Write(tag, attrs, true); }

void SvgDocument::Line(Px a, Px b, const ShapeStyle& style) {
  SvgAttrs attrs = {
      {"x1", SvgNum(a.x)}, {"y1", SvgNum(a.y)}, {"x2", SvgNum(b.x)}, {"y2", SvgNum(b.y)}};
  AddStyle(style, &attrs);
  Empty("line", attrs);
}

void SvgDocument::Polyline(const std::vector<Px>& points, const ShapeStyle& style) {
  SvgAttrs attrs = {{"points", Points(points)}};
  AddStyle(style, &attrs);
  attrs.emplace_back("stroke-linejoin", "round");
  Empty("polyline", attrs);
}

void SvgDocument::Polygon(const std::vector<Px>& points, const ShapeStyle& style) {
  SvgAttrs attrs = {{"points", Points(points)}};
  AddStyle(style, &attrs);
  Empty("polygon", attrs);
}

void SvgDocument::Circle(Px centre, double radius_px, const ShapeStyle& style) {
  SvgAttrs attrs = {{"cx", SvgNum(centre.x)}, {"cy", SvgNum(centre.y)}, {"r", SvgNum(radius_px)}};
  AddStyle(style, &attrs);
  Empty("circle", attrs);
}

void SvgDocument::Rect(Px top_left, double width_px, double height_px, const ShapeStyle& style) {
  SvgAttrs attrs = {{"x", SvgNum(top_left.x)},
                    {"y", SvgNum(top_left.y)},
                    {"width", SvgNum(width_px)},
                    {"height", SvgNum(height_px)}};
  AddStyle(style, &attrs);
  Empty("rect", attrs);
}

void SvgDocument::Text(Px anchor, std::string_view text, const TextStyle& style) {
  SvgAttrs attrs;
  if (!style.css_class.empty()) attrs.emplace_back("class", style.css_class);
  attrs.emplace_back("x", SvgNum(anchor.x));
  attrs.emplace_back("y", SvgNum(anchor.y));
  attrs.emplace_back("font-size", SvgNum(style.size_px));
  attrs.emplace_back("fill", style.fill);
  if (style.anchor != "start") attrs.emplace_back("text-anchor", style.anchor);
  if (style.bold) attrs.emplace_back("font-weight", "bold");
  if (style.halo) {
    attrs.emplace_back("stroke", "#ffffff");
    attrs.emplace_back("stroke-width", "3");
    attrs.emplace_back("stroke-linejoin", "round");
    attrs.emplace_back("paint-order", "stroke");
  }
  if (style.rotate_deg != 0.0)
    attrs.emplace_back("transform", "rotate(" + SvgNum(style.rotate_deg) + " " + SvgNum(anchor.x) +
                                        " " + SvgNum(anchor.y) + ")");
  out_ += std::string(open_.size() * 2, ' ') + "<text";
  for (const auto& [name, value] : attrs) out_ += " " + name + "=\"" + EscapeXml(value) + "\"";
  out_ += ">" + EscapeXml(text) + "</text>\n";
}

std::string SvgDocument::Finish() {
  while (open_.size() > 1) Close();
  if (!open_.empty()) {
    open_.pop_back();
    out_ += "</svg>\n";
  }
  return std::move(out_);
}

}  // namespace figures
