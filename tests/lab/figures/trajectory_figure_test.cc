#include "lab/figures/trajectory_figure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/lab/figures/xml_check.h"

namespace figures {
namespace {

using figures_test::ParseXml;
using figures_test::XmlDoc;
using figures_test::XmlElement;

TracePoint Pt(double t_s, double x, double y, double rtv, bool decided = true) {
  TracePoint p;
  p.t_s = t_s;
  p.x_m = x;
  p.y_m = y;
  p.rtv = rtv;
  p.alpha = 1.0;
  p.decided = decided;
  return p;
}

// Arena +-4 m, two rectangles and one open wall; IQN(1.0) crashes after 3 steps with RTV
// 0, 0.5, 1; ART-IQN reaches after 5 steps, one point every 0.5 s.
TrajectoryFigureInput HandBuilt() {
  TrajectoryFigureInput in;
  in.world.arena_half_width_m = 4.0f;
  in.world.obstacles = {engine::MakeRect(1.0f, 0.0f, 1.0f, 0.5f),
                        engine::MakeRect(-2.0f, -1.0f, 0.6f, 0.4f),
                        engine::MakePolyline({{-3.0f, 2.0f}, {-2.0f, 2.0f}, {-2.0f, 3.0f}}, false)};
  in.world.start = {0.0f, -3.0f};
  in.world.goal = {0.5f, 2.5f};
  in.goal_radius_m = 0.1;
  in.title = "env <3> & \"friends\"";
  AgentTrace a;
  a.name = "IQN(1.0)";
  a.outcome = "collision";
  a.steps = 3;
  a.points = {Pt(0.0, 0, -3, 0.0), Pt(0.1, 0, -2, 0.5), Pt(0.2, 0, -1, 1.0),
              Pt(0.3, 0, -0.5, 1.0, false)};
  AgentTrace b;
  b.name = "ART-IQN";
  b.outcome = "reached";
  b.steps = 5;
  for (int i = 0; i <= 5; ++i) b.points.push_back(Pt(0.5 * i, 0.1 * i, -3 + i, 0.2, i < 5));
  in.agents = {a, b};
  return in;
}

XmlDoc Render(const TrajectoryFigureInput& in) {
  engine::StatusOr<std::string> svg = BuildTrajectoryFigure(in);
  EXPECT_TRUE(svg.ok()) << svg.status().ToString();
  if (!svg.ok()) return {};
  XmlDoc doc = ParseXml(*svg);
  EXPECT_TRUE(doc.ok) << doc.error;
  return doc;
}

size_t CountClass(const XmlDoc& doc, const std::string& cls) {
  return static_cast<size_t>(std::count_if(doc.elements.begin(), doc.elements.end(),
                                           [&](const XmlElement& e) { return e.HasClass(cls); }));
}

std::vector<std::pair<double, double>> Points(const XmlElement& e) {
  std::vector<std::pair<double, double>> out;
  std::stringstream ss(e.attrs.at("points"));
  double x, y;
  char comma;
  while (ss >> x >> comma >> y) out.emplace_back(x, y);
  return out;
}

TEST(TrajectoryFigure, WellFormedWithItsFixedViewBox) {
  const XmlDoc doc = Render(HandBuilt());
  ASSERT_TRUE(doc.ok);
  EXPECT_EQ(doc.elements[0].tag, "svg");
  EXPECT_EQ(doc.elements[0].attrs.at("viewBox"), "0 0 640 640");
  ASSERT_EQ(doc.Find("text", "title").size(), 1u);
  EXPECT_EQ(doc.Find("text", "title")[0]->text, "env <3> & \"friends\"");
}

TEST(TrajectoryFigure, OnePolygonPerClosedObstacle) {
  const XmlDoc doc = Render(HandBuilt());
  const auto polygons = doc.Find("polygon", "obstacle");
  ASSERT_EQ(polygons.size(), 2u);
  EXPECT_EQ(doc.Find("polyline", "obstacle").size(), 1u);  // the open wall
  // The 1 x 0.5 m box at (1, 0): x in [0.5, 1.5] m -> [307.5, 362.5] px; y in [-0.25, 0.25] m
  // -> [246.25, 273.75] px (440 px for 8 m from the box at (60, 40), y up).
  const auto pts = Points(*polygons[0]);
  ASSERT_EQ(pts.size(), 4u);
  double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
  for (auto [x, y] : pts) {
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  }
  EXPECT_NEAR(x_lo, 307.5, 0.01);
  EXPECT_NEAR(x_hi, 362.5, 0.01);
  EXPECT_NEAR(y_lo, 246.25, 0.01);
  EXPECT_NEAR(y_hi, 273.75, 0.01);
}

TEST(TrajectoryFigure, GoalStartAndWallsWhereTheScalePutsThem) {
  const XmlDoc doc = Render(HandBuilt());
  const auto goal = doc.Find("circle", "goal");
  ASSERT_EQ(goal.size(), 1u);
  EXPECT_NEAR(goal[0]->Num("cx"), 307.5, 0.01);  // 60 + (0.5 + 4) / 8 * 440
  EXPECT_NEAR(goal[0]->Num("cy"), 122.5, 0.01);  // 480 - (2.5 + 4) / 8 * 440
  EXPECT_NEAR(goal[0]->Num("r"), 5.5, 0.01);     // the 0.1 m goal radius
  const auto start = doc.Find("circle", "start");
  ASSERT_EQ(start.size(), 1u);
  EXPECT_NEAR(start[0]->Num("cx"), 280.0, 0.01);
  EXPECT_NEAR(start[0]->Num("cy"), 425.0, 0.01);
  const auto walls = doc.Find("rect", "walls");
  ASSERT_EQ(walls.size(), 1u);
  EXPECT_DOUBLE_EQ(walls[0]->Num("x"), 60);
  EXPECT_DOUBLE_EQ(walls[0]->Num("y"), 40);
  EXPECT_DOUBLE_EQ(walls[0]->Num("width"), 440);
}

TEST(TrajectoryFigure, OneColouredSegmentPerStep) {
  const XmlDoc doc = Render(HandBuilt());
  EXPECT_EQ(doc.Find("line", "seg").size(), 8u);
  const auto a = doc.Find("line", "seg agent0");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(doc.Find("line", "seg agent1").size(), 5u);
  // The first segment starts at the start and goes 1 m up: 55 px.
  EXPECT_NEAR(a[0]->Num("x1"), 280.0, 0.01);
  EXPECT_NEAR(a[0]->Num("y1"), 425.0, 0.01);
  EXPECT_NEAR(a[0]->Num("y2"), 370.0, 0.01);
  // RTV domain [0, 1] (the largest RTV is on a tick): colours are the map's 0, 0.5 and 1.
  EXPECT_EQ(a[0]->attrs.at("stroke"), "#440154");
  EXPECT_EQ(a[1]->attrs.at("stroke"), "#21908c");
  EXPECT_EQ(a[2]->attrs.at("stroke"), "#fde725");
  // The dashed agent's pattern runs on along its path: the second segment starts 55 px in.
  const auto b = doc.Find("line", "seg agent1");
  EXPECT_EQ(b[0]->attrs.count("stroke-dashoffset"), 0u);
  ASSERT_EQ(b[1]->attrs.count("stroke-dashoffset"), 1u);
  EXPECT_NEAR(b[1]->Num("stroke-dashoffset"), -std::hypot(0.1 * 55, 55), 0.02);
}

TEST(TrajectoryFigure, MarkersLegendAndColourBar) {
  const XmlDoc doc = Render(HandBuilt());
  EXPECT_EQ(CountClass(doc, "marker agent0"), 1u);  // t = 0 only: the episode lasts 0.3 s
  EXPECT_EQ(CountClass(doc, "marker agent1"), 3u);  // t = 0, 1, 2 s
  EXPECT_EQ(CountClass(doc, "end"), 2u);
  EXPECT_EQ(doc.Find("line", "crash").size(), 2u);  // a cross on the collision only
  const auto legend = doc.Find("text", "legend");
  ASSERT_EQ(legend.size(), 2u);
  EXPECT_EQ(legend[0]->text, "IQN(1.0): collision, 3 steps");
  EXPECT_EQ(legend[1]->text, "ART-IQN: reached, 5 steps");
  const auto stops = doc.Find("stop");
  ASSERT_GE(stops.size(), 2u);
  EXPECT_EQ(stops.front()->attrs.at("stop-color"), "#440154");
  EXPECT_EQ(stops.back()->attrs.at("stop-color"), "#fde725");
  EXPECT_EQ(doc.Find("rect", "colorbar").size(), 1u);
  bool rtv_title = false;
  for (const XmlElement* t : doc.Find("text")) rtv_title |= t->text == "RTV";
  EXPECT_TRUE(rtv_title);
}

TEST(TrajectoryFigure, RefusesBadInputNamingTheField) {
  TrajectoryFigureInput in = HandBuilt();
  in.world.arena_half_width_m = 0.0f;
  engine::StatusOr<std::string> svg = BuildTrajectoryFigure(in);
  ASSERT_FALSE(svg.ok());
  EXPECT_EQ(svg.status().field(), "world.arena_half_width_m");

  in = HandBuilt();
  in.agents[1].points[2].x_m = std::numeric_limits<double>::quiet_NaN();
  svg = BuildTrajectoryFigure(in);
  ASSERT_FALSE(svg.ok());
  EXPECT_EQ(svg.status().field(), "agents[1].points");

  in = HandBuilt();
  in.goal_radius_m = -1.0;
  EXPECT_EQ(BuildTrajectoryFigure(in).status().field(), "goal_radius_m");
}

TEST(TrajectoryFigure, NoAgentsStillDrawsTheArena) {
  TrajectoryFigureInput in = HandBuilt();
  in.agents.clear();
  const XmlDoc doc = Render(in);
  EXPECT_EQ(doc.Find("line", "seg").size(), 0u);
  EXPECT_EQ(doc.Find("polygon", "obstacle").size(), 2u);
}

}  // namespace
}  // namespace figures
