#include "lab/figures/risk_figure.h"

#include <sstream>

#include <gtest/gtest.h>

#include "tests/lab/figures/xml_check.h"

namespace figures {
namespace {

using figures_test::ParseXml;
using figures_test::XmlDoc;

AgentTrace Art() {
  AgentTrace t;
  t.name = "ART-IQN";
  t.outcome = "reached";
  t.steps = 4;
  const double rtv[] = {0.1, 0.3, 0.2, 0.05};
  const double alpha[] = {1.0, 0.8, 0.6, 0.7};
  for (int i = 0; i < 4; ++i) {
    TracePoint p;
    p.t_s = 0.1 * i;
    p.rtv = rtv[i];
    p.alpha = alpha[i];
    t.points.push_back(p);
  }
  TracePoint last;  // the final position: no decision, not plotted
  last.t_s = 0.4;
  last.rtv = 9.0;
  last.alpha = 0.0;
  last.decided = false;
  t.points.push_back(last);
  return t;
}

std::vector<std::pair<double, double>> Points(const std::string& text) {
  std::vector<std::pair<double, double>> out;
  std::stringstream ss(text);
  double x, y;
  char comma;
  while (ss >> x >> comma >> y) out.emplace_back(x, y);
  return out;
}

TEST(RiskFigure, OnePointPerDecisionOnBothAxes) {
  engine::StatusOr<std::string> svg = BuildRiskFigure(Art(), "RTV & alpha <ART>");
  ASSERT_TRUE(svg.ok()) << svg.status().ToString();
  const XmlDoc doc = ParseXml(*svg);
  ASSERT_TRUE(doc.ok) << doc.error;
  EXPECT_EQ(doc.elements[0].attrs.at("viewBox"), "0 0 640 400");
  EXPECT_EQ(doc.Find("text", "title")[0]->text, "RTV & alpha <ART>");

  ASSERT_EQ(doc.Find("polyline", "rtv").size(), 1u);
  ASSERT_EQ(doc.Find("polyline", "alpha").size(), 1u);
  const auto rtv = Points(doc.Find("polyline", "rtv")[0]->attrs.at("points"));
  const auto alpha = Points(doc.Find("polyline", "alpha")[0]->attrs.at("points"));
  ASSERT_EQ(rtv.size(), 4u);  // the undecided final point is left out
  ASSERT_EQ(alpha.size(), 4u);
  // Time domain [0, 0.3] s (step 0.05) over x 70..550. RTV ticks [0, 0.3] (step 0.1) widened
  // by 4% of 0.3 at each end: [-0.012, 0.312]; alpha [-0.04, 1.04]; both over y 340..50.
  EXPECT_NEAR(rtv[0].first, 70.0, 0.01);
  EXPECT_NEAR(rtv[0].second, 239.75, 0.01);  // 340 - 0.112 / 0.324 * 290
  EXPECT_NEAR(rtv[1].second, 60.74, 0.01);   // RTV 0.3: 340 - 0.312 / 0.324 * 290
  EXPECT_NEAR(rtv[3].first, 550.0, 0.01);
  EXPECT_NEAR(alpha[0].second, 60.74, 0.01);   // alpha 1: 340 - 1.04 / 1.08 * 290
  EXPECT_NEAR(alpha[1].first, 230.0, 0.01);    // t = 0.1 s: 70 + 0.1 / 0.3 * 480
  EXPECT_NEAR(alpha[1].second, 114.44, 0.01);  // alpha 0.8: 340 - 0.84 / 1.08 * 290

  bool time_title = false, alpha_title = false;
  for (const auto* t : doc.Find("text")) {
    time_title |= t->text == "time [s]";
    alpha_title |= t->text == "CVaR \xce\xb1";
  }
  EXPECT_TRUE(time_title);
  EXPECT_TRUE(alpha_title);
}

TEST(RiskFigure, RefusesATraceWithoutDecisions) {
  AgentTrace t = Art();
  for (TracePoint& p : t.points) p.decided = false;
  engine::StatusOr<std::string> svg = BuildRiskFigure(t, "x");
  ASSERT_FALSE(svg.ok());
  EXPECT_EQ(svg.status().field(), "trace.points");
}

}  // namespace
}  // namespace figures
