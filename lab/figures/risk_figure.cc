#include "lab/figures/risk_figure.h"

#include <algorithm>
#include <cmath>

#include "lab/figures/svg_writer.h"

namespace figures {
namespace {

constexpr const char* kRtvColour = "#1f6fb4";
constexpr const char* kAlphaColour = "#d95f02";
constexpr const char* kAlphaDash = "7 4";

void DrawKey(SvgDocument* doc, double x0, double y0, const std::string& name,
             const std::string& colour, const std::string& dash) {
  ShapeStyle s = Stroked(colour, 2.0);
  s.dash = dash;
  doc->Line({x0, y0 - 4}, {x0 + 30, y0 - 4}, s);
  TextStyle t;
  t.size_px = 13.0;
  t.fill = colour;
  doc->Text({x0 + 36, y0}, name, t);
}

}  // namespace

engine::StatusOr<std::string> BuildRiskFigure(const AgentTrace& trace, const std::string& title) {
  std::vector<const TracePoint*> decisions;
  double t_max = 0.0, rtv_max = 0.0;
  for (const TracePoint& p : trace.points) {
    if (!p.decided) continue;
    if (!std::isfinite(p.t_s))
      return engine::Status::InvalidArgument("trace.points", "has a non-finite time");
    decisions.push_back(&p);
    t_max = std::max(t_max, p.t_s);
    if (std::isfinite(p.rtv)) rtv_max = std::max(rtv_max, p.rtv);
  }
  if (decisions.empty())
    return engine::Status::InvalidArgument("trace.points", "has no decision to plot");

  const PlotBox& box = kRiskBox;
  const Ticks t_ticks = NiceDomain(0.0, t_max > 0.0 ? t_max : 1.0, 10);
  const Ticks rtv_ticks = NiceDomain(0.0, rtv_max > 0.0 ? rtv_max : 1.0, 6);
  const Ticks alpha_ticks = NiceTicks(0.0, 1.0, 6);
  const LinearScale x = {t_ticks.lo, t_ticks.hi, box.left_px, box.right_px()};
  const double rtv_pad = kRiskMarginFraction * (rtv_ticks.hi - rtv_ticks.lo);
  const LinearScale y_rtv = {rtv_ticks.lo - rtv_pad, rtv_ticks.hi + rtv_pad, box.bottom_px(),
                             box.top_px};
  const LinearScale y_alpha = {-kRiskMarginFraction, 1.0 + kRiskMarginFraction, box.bottom_px(),
                               box.top_px};

  SvgDocument doc(kRiskWidthPx, kRiskHeightPx);
  TextStyle heading;
  heading.size_px = 15.0;
  heading.anchor = "middle";
  heading.bold = true;
  heading.css_class = "title";
  doc.Text({box.left_px + box.width_px / 2.0, 22.0}, title, heading);
  DrawGrid(&doc, box, x, t_ticks, true);
  DrawGrid(&doc, box, y_rtv, rtv_ticks, false);

  // Non-finite values (a failed decision) are left out rather than drawn at an edge.
  std::vector<Px> rtv, alpha;
  for (const TracePoint* p : decisions) {
    if (std::isfinite(p->rtv)) rtv.push_back({x.Map(p->t_s), y_rtv.Map(p->rtv)});
    if (std::isfinite(p->alpha)) alpha.push_back({x.Map(p->t_s), y_alpha.Map(p->alpha)});
  }
  doc.Polyline(rtv, Stroked(kRtvColour, 2.0, "rtv"));
  ShapeStyle alpha_style = Stroked(kAlphaColour, 2.0, "alpha");
  alpha_style.dash = kAlphaDash;
  doc.Polyline(alpha, alpha_style);

  doc.Rect({box.left_px, box.top_px}, box.width_px, box.height_px, Stroked("#222222", 1.0));
  DrawAxis(&doc, box, AxisSide::kBottom, x, t_ticks, "time [s]");
  DrawAxis(&doc, box, AxisSide::kLeft, y_rtv, rtv_ticks, "RTV", kRtvColour);
  DrawAxis(&doc, box, AxisSide::kRight, y_alpha, alpha_ticks, "CVaR \xce\xb1", kAlphaColour);
  DrawKey(&doc, box.left_px + 8.0, box.top_px - 8.0, "RTV", kRtvColour, "");
  DrawKey(&doc, box.left_px + 110.0, box.top_px - 8.0, "CVaR \xce\xb1", kAlphaColour, kAlphaDash);
  return doc.Finish();
}

}  // namespace figures
