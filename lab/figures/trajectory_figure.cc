#include "lab/figures/trajectory_figure.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "lab/figures/colormap.h"
#include "lab/figures/svg_writer.h"

namespace figures {
namespace {

constexpr double kColorbarLeftPx = 530.0;
constexpr double kColorbarWidthPx = 14.0;
constexpr double kLegendTopPx = 552.0;
constexpr double kLegendRowPx = 22.0;
constexpr int kLegendRows = 4;
constexpr double kLegendColumnPx = 270.0;
constexpr double kTrajectoryLinePx = 2.6;
constexpr double kMarkerPx = 4.0;

enum class Marker { kCircle, kSquare, kTriangle, kDiamond, kTriangleDown };

// Agent k's look. Colour carries RTV, so agents are told apart by dash and marker.
struct AgentLook {
  const char* dash;
  Marker marker;
};
// Eight distinct looks: up to Table II's seven agents each get their own.
constexpr std::array<AgentLook, 8> kLooks = {{{"", Marker::kCircle},
                                              {"8 4", Marker::kSquare},
                                              {"2 4", Marker::kTriangle},
                                              {"10 3 2 3", Marker::kDiamond},
                                              {"4 2", Marker::kTriangleDown},
                                              {"14 4", Marker::kCircle},
                                              {"6 2 2 2 2 2", Marker::kSquare},
                                              {"", Marker::kDiamond}}};

const AgentLook& LookOf(size_t agent) { return kLooks[agent % kLooks.size()]; }

void DrawMarker(SvgDocument* doc, Marker kind, Px c, double size_px, const ShapeStyle& style) {
  const double s = size_px;
  switch (kind) {
    case Marker::kCircle:
      doc->Circle(c, s, style);
      break;
    case Marker::kSquare:
      doc->Rect({c.x - s * 0.9, c.y - s * 0.9}, 1.8 * s, 1.8 * s, style);
      break;
    case Marker::kTriangle:
      doc->Polygon(
          {{c.x, c.y - 1.2 * s}, {c.x + 1.1 * s, c.y + 0.8 * s}, {c.x - 1.1 * s, c.y + 0.8 * s}},
          style);
      break;
    case Marker::kDiamond:
      doc->Polygon({{c.x, c.y - 1.3 * s}, {c.x + s, c.y}, {c.x, c.y + 1.3 * s}, {c.x - s, c.y}},
                   style);
      break;
    case Marker::kTriangleDown:
      doc->Polygon(
          {{c.x, c.y + 1.2 * s}, {c.x + 1.1 * s, c.y - 0.8 * s}, {c.x - 1.1 * s, c.y - 0.8 * s}},
          style);
      break;
  }
}

engine::Status Validate(const TrajectoryFigureInput& in) {
  const double w = in.world.arena_half_width_m;
  if (!std::isfinite(w) || w <= 0.0)
    return engine::Status::InvalidArgument("world.arena_half_width_m", "must be > 0");
  if (!std::isfinite(in.goal_radius_m) || in.goal_radius_m < 0.0)
    return engine::Status::InvalidArgument("goal_radius_m", "must be >= 0");
  auto finite = [](double x, double y) { return std::isfinite(x) && std::isfinite(y); };
  if (!finite(in.world.start.x, in.world.start.y))
    return engine::Status::InvalidArgument("world.start", "must be finite");
  if (!finite(in.world.goal.x, in.world.goal.y))
    return engine::Status::InvalidArgument("world.goal", "must be finite");
  for (size_t i = 0; i < in.world.obstacles.size(); ++i)
    for (const engine::Vec2& p : in.world.obstacles[i].points)
      if (!finite(p.x, p.y))
        return engine::Status::InvalidArgument("world.obstacles[" + std::to_string(i) + "]",
                                               "has a non-finite point");
  for (size_t a = 0; a < in.agents.size(); ++a)
    for (const TracePoint& p : in.agents[a].points)
      if (!finite(p.x_m, p.y_m) || !std::isfinite(p.t_s))
        return engine::Status::InvalidArgument("agents[" + std::to_string(a) + "].points",
                                               "has a non-finite position or time");
  return engine::Status::Ok();
}

// The colour domain: 0 up to a round number at or above the largest RTV drawn.
Ticks RtvTicks(const TrajectoryFigureInput& in) {
  double max_rtv = 0.0;
  for (const AgentTrace& a : in.agents)
    for (const TracePoint& p : a.points)
      if (std::isfinite(p.rtv)) max_rtv = std::max(max_rtv, p.rtv);
  return NiceDomain(0.0, max_rtv > 0.0 ? max_rtv : 1.0, 6);
}

std::string RtvColour(double rtv, const Ticks& domain) {
  if (!std::isfinite(rtv)) return "#bdbdbd";
  return HexColor(Viridis((rtv - domain.lo) / (domain.hi - domain.lo)));
}

void DrawWorld(SvgDocument* doc, const TrajectoryFigureInput& in, const LinearScale& x,
               const LinearScale& y) {
  auto px = [&](engine::Vec2 p) { return Px{x.Map(p.x), y.Map(p.y)}; };
  doc->Open("g", {{"class", "world"}});
  for (const engine::Obstacle& o : in.world.obstacles) {
    std::vector<Px> pts;
    for (const engine::Vec2& p : o.points) pts.push_back(px(p));
    if (o.closed) {
      ShapeStyle s = Filled("#b4b4b4", 1.0, "obstacle");
      s.stroke = "#555555";
      doc->Polygon(pts, s);
    } else {
      ShapeStyle s = Stroked("#555555", 3.0, "obstacle");
      s.linecap = "round";
      doc->Polyline(pts, s);
    }
  }
  doc->Rect({kTrajectoryBox.left_px, kTrajectoryBox.top_px}, kTrajectoryBox.width_px,
            kTrajectoryBox.height_px, Stroked("#222222", 3.0, "walls"));

  const Px goal = px(in.world.goal);
  ShapeStyle goal_style = Filled("#d62728", 0.3, "goal");
  goal_style.stroke = "#d62728";
  goal_style.stroke_width_px = 1.5;
  doc->Circle(goal, x.Length(in.goal_radius_m), goal_style);
  // The cross keeps a 0.1 m goal visible at this scale.
  const ShapeStyle cross = Stroked("#d62728", 1.5);
  doc->Line({goal.x - 7, goal.y}, {goal.x + 7, goal.y}, cross);
  doc->Line({goal.x, goal.y - 7}, {goal.x, goal.y + 7}, cross);

  const Px start = px(in.world.start);
  doc->Circle(start, 8.0, Stroked("#111111", 1.5));
  doc->Circle(start, 4.0, Filled("#111111", 1.0, "start"));
  doc->Close();
}

// After the trajectories, so no line covers the words.
void DrawPlaceLabels(SvgDocument* doc, const TrajectoryFigureInput& in, const LinearScale& x,
                     const LinearScale& y) {
  TextStyle label;
  label.size_px = 13.0;
  label.fill = "#d62728";
  label.bold = true;
  label.halo = true;
  const double goal_r_px = x.Length(in.goal_radius_m);
  doc->Text({x.Map(in.world.goal.x) + std::max(10.0, goal_r_px * 0.7 + 4.0),
             y.Map(in.world.goal.y) - std::max(8.0, goal_r_px * 0.7)},
            "goal", label);
  label.fill = "#111111";
  doc->Text({x.Map(in.world.start.x) + 11, y.Map(in.world.start.y) + 16}, "start", label);
}

void DrawTrajectory(SvgDocument* doc, size_t k, const AgentTrace& agent, const Ticks& rtv,
                    double marker_every_s, const LinearScale& x, const LinearScale& y) {
  const AgentLook& look = LookOf(k);
  const std::string tag = "agent" + std::to_string(k);
  doc->Open("g", {{"class", "trajectory"}, {"data-agent", agent.name}});
  // Per-segment lines so each carries its own colour; the dash offset runs on along the path so
  // the pattern does not restart at every (short) segment.
  double run_px = 0.0;
  for (size_t i = 0; i + 1 < agent.points.size(); ++i) {
    const TracePoint& a = agent.points[i];
    const TracePoint& b = agent.points[i + 1];
    const Px pa{x.Map(a.x_m), y.Map(a.y_m)}, pb{x.Map(b.x_m), y.Map(b.y_m)};
    ShapeStyle s = Stroked(RtvColour(a.rtv, rtv), kTrajectoryLinePx, "seg " + tag);
    s.dash = look.dash;
    s.dash_offset_px = run_px;
    s.linecap = s.dash.empty() ? "round" : "butt";
    doc->Line(pa, pb, s);
    run_px += std::hypot(pb.x - pa.x, pb.y - pa.y);
  }
  ShapeStyle marker = Filled("#ffffff", 1.0, "marker " + tag);
  marker.stroke = "#222222";
  marker.stroke_width_px = 1.2;
  double next_marker_s = 0.0;
  for (const TracePoint& p : agent.points) {
    if (marker_every_s <= 0.0 || p.t_s + 1e-9 < next_marker_s) continue;
    DrawMarker(doc, look.marker, {x.Map(p.x_m), y.Map(p.y_m)}, kMarkerPx, marker);
    next_marker_s += marker_every_s * std::floor((p.t_s - next_marker_s) / marker_every_s + 1.0);
  }
  if (!agent.points.empty()) {  // the end point, larger; a collision also gets a red cross
    const TracePoint& e = agent.points.back();
    const Px pe{x.Map(e.x_m), y.Map(e.y_m)};
    ShapeStyle end = marker;
    end.css_class = "end " + tag;
    end.fill = "#222222";
    DrawMarker(doc, look.marker, pe, kMarkerPx * 1.3, end);
    if (agent.outcome == "collision") {
      const ShapeStyle cross = Stroked("#d62728", 2.5, "crash " + tag);
      doc->Line({pe.x - 7, pe.y - 7}, {pe.x + 7, pe.y + 7}, cross);
      doc->Line({pe.x - 7, pe.y + 7}, {pe.x + 7, pe.y - 7}, cross);
    }
  }
  doc->Close();
}

void DrawColorbar(SvgDocument* doc, const Ticks& rtv) {
  const PlotBox bar = {kColorbarLeftPx, kTrajectoryBox.top_px, kColorbarWidthPx,
                       kTrajectoryBox.height_px};
  doc->Open("defs");
  doc->Open("linearGradient",
            {{"id", "rtv-gradient"}, {"x1", "0"}, {"y1", "1"}, {"x2", "0"}, {"y2", "0"}});
  for (int i = 0; i <= 16; ++i) {
    const double t = i / 16.0;
    doc->Empty("stop", {{"offset", SvgNum(t)}, {"stop-color", HexColor(Viridis(t))}});
  }
  doc->Close();
  doc->Close();
  ShapeStyle fill = Filled("url(#rtv-gradient)", 1.0, "colorbar");
  fill.stroke = "#222222";
  doc->Rect({bar.left_px, bar.top_px}, bar.width_px, bar.height_px, fill);
  const LinearScale scale = {rtv.lo, rtv.hi, bar.bottom_px(), bar.top_px};
  DrawAxis(doc, bar, AxisSide::kRight, scale, rtv, "RTV");
}

void DrawLegend(SvgDocument* doc, const std::vector<AgentTrace>& agents) {
  doc->Open("g", {{"class", "legend-box"}});
  TextStyle text;
  text.size_px = 13.0;
  text.css_class = "legend";
  for (size_t k = 0; k < agents.size(); ++k) {
    const AgentLook& look = LookOf(k);
    const size_t column = k / kLegendRows;  // legend entries fill columns of kLegendRows
    const double x0 = kTrajectoryBox.left_px + static_cast<double>(column) * kLegendColumnPx;
    const double y0 = kLegendTopPx + static_cast<double>(k % kLegendRows) * kLegendRowPx;
    ShapeStyle sample = Stroked("#333333", kTrajectoryLinePx);
    sample.dash = look.dash;
    doc->Line({x0, y0 - 4}, {x0 + 40, y0 - 4}, sample);
    ShapeStyle marker = Filled("#ffffff");
    marker.stroke = "#222222";
    marker.stroke_width_px = 1.2;
    DrawMarker(doc, look.marker, {x0 + 20, y0 - 4}, kMarkerPx, marker);
    const AgentTrace& a = agents[k];
    doc->Text({x0 + 48, y0}, a.name + ": " + a.outcome + ", " + std::to_string(a.steps) + " steps",
              text);
  }
  doc->Close();
}

}  // namespace

engine::StatusOr<std::string> BuildTrajectoryFigure(const TrajectoryFigureInput& input) {
  ENGINE_RETURN_IF_ERROR(Validate(input));
  const double w = input.world.arena_half_width_m;
  const PlotBox& box = kTrajectoryBox;
  const LinearScale x = {-w, w, box.left_px, box.right_px()};
  const LinearScale y = {-w, w, box.bottom_px(), box.top_px};
  const Ticks ticks = NiceTicks(-w, w, 9);
  const Ticks rtv = RtvTicks(input);

  SvgDocument doc(kTrajectoryWidthPx, kTrajectoryHeightPx);
  TextStyle title;
  title.size_px = 15.0;
  title.anchor = "middle";
  title.bold = true;
  title.css_class = "title";
  doc.Text({kTrajectoryWidthPx / 2.0, 24.0}, input.title, title);
  if (input.marker_every_s > 0.0) {
    TextStyle note;
    note.size_px = 11.0;
    note.anchor = "end";
    note.fill = "#666666";
    doc.Text({box.right_px(), box.bottom_px() + 39.0},
             "markers every " + SvgNum(input.marker_every_s) + " s", note);
  }
  DrawGrid(&doc, box, x, ticks, true);
  DrawGrid(&doc, box, y, ticks, false);
  DrawWorld(&doc, input, x, y);
  for (size_t k = 0; k < input.agents.size(); ++k)
    DrawTrajectory(&doc, k, input.agents[k], rtv, input.marker_every_s, x, y);
  DrawPlaceLabels(&doc, input, x, y);
  DrawAxis(&doc, box, AxisSide::kBottom, x, ticks, "x [m]");
  DrawAxis(&doc, box, AxisSide::kLeft, y, ticks, "y [m]");
  DrawColorbar(&doc, rtv);
  DrawLegend(&doc, input.agents);
  return doc.Finish();
}

}  // namespace figures
