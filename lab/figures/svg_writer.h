// A tiny SVG writer: one document of a fixed pixel size, built element by element. Text and
// attribute values are escaped, every opened element is closed by Finish(), so the output is
// always well-formed XML. Shapes take pixel coordinates (the y axis points down, as in SVG).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace figures {

struct Px {
  double x = 0.0;
  double y = 0.0;
};

// Attribute name/value pairs in output order; values are escaped by the writer, names are
// trusted identifiers chosen by the caller.
using SvgAttrs = std::vector<std::pair<std::string, std::string>>;

struct ShapeStyle {
  std::string stroke = "none";
  double stroke_width_px = 1.0;
  std::string fill = "none";
  std::string dash;             // stroke-dasharray, e.g. "6 3"; empty: solid
  double dash_offset_px = 0.0;  // continues a dash pattern across consecutive segments
  double opacity = 1.0;         // fill-opacity (strokes stay opaque)
  std::string linecap;          // stroke-linecap; empty: SVG's default (butt)
  std::string css_class;        // class attribute, lets tests and stylesheets find elements
};

struct TextStyle {
  double size_px = 13.0;
  std::string anchor = "start";  // text-anchor: start, middle, end
  std::string fill = "#222222";
  double rotate_deg = 0.0;  // about the anchor point
  bool bold = false;
  bool halo = false;  // a white outline under the glyphs keeps labels readable over lines
  std::string css_class;
};

// Shorthands: an outline only, or a fill only.
ShapeStyle Stroked(const std::string& colour, double width_px, const std::string& css_class = {});
ShapeStyle Filled(const std::string& colour, double opacity = 1.0,
                  const std::string& css_class = {});

// &, <, >, " and ' as entities.
std::string EscapeXml(std::string_view text);
// A coordinate or length: two decimals at most, trailing zeros dropped; non-finite -> "0".
std::string SvgNum(double value);

class SvgDocument {
 public:
  // A white page of width_px x height_px (also its viewBox).
  SvgDocument(double width_px, double height_px);

  void Open(const std::string& tag, const SvgAttrs& attrs = {});
  void Close();  // the innermost open element; no-op at the root
  void Empty(const std::string& tag, const SvgAttrs& attrs);

  void Line(Px a, Px b, const ShapeStyle& style);
  void Polyline(const std::vector<Px>& points, const ShapeStyle& style);
  void Polygon(const std::vector<Px>& points, const ShapeStyle& style);
  void Circle(Px centre, double radius_px, const ShapeStyle& style);
  void Rect(Px top_left, double width_px, double height_px, const ShapeStyle& style);
  void Text(Px anchor, std::string_view text, const TextStyle& style);

  // Closes every open element and returns the document. The writer is spent afterwards.
  std::string Finish();

 private:
  void Write(const std::string& tag, const SvgAttrs& attrs, bool empty);
  std::string out_;
  std::vector<std::string> open_;  // stack of open tags, the root <svg> first
};

}  // namespace figures
