#include "lab/figures/svg_writer.h"

#include <limits>

#include <gtest/gtest.h>

#include "tests/lab/figures/xml_check.h"

namespace figures {
namespace {

using figures_test::ParseXml;

TEST(EscapeXml, EscapesMarkupAndQuotes) {
  EXPECT_EQ(EscapeXml("a<b & \"c\" 'd' >"), "a&lt;b &amp; &quot;c&quot; &apos;d&apos; &gt;");
  EXPECT_EQ(EscapeXml("plain IQN(0.1)"), "plain IQN(0.1)");
  EXPECT_EQ(EscapeXml("&amp;"), "&amp;amp;");  // escaped again: text is never trusted as markup
}

TEST(SvgNum, TwoDecimalsAtMost) {
  EXPECT_EQ(SvgNum(1.0), "1");
  EXPECT_EQ(SvgNum(2.5), "2.5");
  EXPECT_EQ(SvgNum(12.126), "12.13");
  EXPECT_EQ(SvgNum(-0.001), "0");
  EXPECT_EQ(SvgNum(std::numeric_limits<double>::quiet_NaN()), "0");
}

TEST(SvgDocument, TextIsEscapedAndTheDocumentIsWellFormed) {
  SvgDocument doc(100, 50);
  doc.Open("g", {{"class", "a&b"}, {"data-name", "say \"hi\""}});
  doc.Text({10, 20}, "x < y & \"z\" 'w'", TextStyle());
  doc.Line({0, 0}, {10, 10}, Stroked("#000000", 1.5, "seg"));
  doc.Open("g");  // left open: Finish closes it
  doc.Circle({5, 5}, 2, Filled("#ff0000", 0.5));
  const std::string svg = doc.Finish();
  EXPECT_EQ(svg.find("x < y"), std::string::npos);
  const figures_test::XmlDoc xml = ParseXml(svg);
  ASSERT_TRUE(xml.ok) << xml.error << "\n" << svg;
  ASSERT_EQ(xml.Find("text").size(), 1u);
  EXPECT_EQ(xml.Find("text")[0]->text, "x < y & \"z\" 'w'");
  ASSERT_EQ(xml.Find("g", "a&b").size(), 1u);
  EXPECT_EQ(xml.Find("g", "a&b")[0]->attrs.at("data-name"), "say \"hi\"");
  ASSERT_EQ(xml.Find("svg").size(), 1u);
  EXPECT_EQ(xml.Find("svg")[0]->attrs.at("viewBox"), "0 0 100 50");
  ASSERT_EQ(xml.Find("line", "seg").size(), 1u);
  EXPECT_EQ(xml.Find("line", "seg")[0]->attrs.at("stroke-width"), "1.5");
  ASSERT_EQ(xml.Find("circle").size(), 1u);
  EXPECT_EQ(xml.Find("circle")[0]->attrs.at("fill-opacity"), "0.5");
}

TEST(SvgDocument, ShapesCarryTheirPoints) {
  SvgDocument doc(10, 10);
  doc.Polygon({{1, 2}, {3.5, 4}, {5, 6.25}}, Filled("#123456"));
  ShapeStyle dashed = Stroked("#000000", 2);
  dashed.dash = "4 2";
  dashed.dash_offset_px = 3;
  doc.Polyline({{0, 0}, {1, 1}}, dashed);
  const figures_test::XmlDoc xml = ParseXml(doc.Finish());
  ASSERT_TRUE(xml.ok) << xml.error;
  EXPECT_EQ(xml.Find("polygon")[0]->attrs.at("points"), "1,2 3.5,4 5,6.25");
  EXPECT_EQ(xml.Find("polyline")[0]->attrs.at("stroke-dasharray"), "4 2");
  // A negative offset moves the pattern on, so a later segment continues an earlier one.
  EXPECT_EQ(xml.Find("polyline")[0]->attrs.at("stroke-dashoffset"), "-3");
}

// The checker must be able to say no, or the well-formedness tests prove nothing.
TEST(XmlCheck, RejectsBrokenDocuments) {
  EXPECT_TRUE(ParseXml("<svg><g/></svg>").ok);
  EXPECT_FALSE(ParseXml("<svg><g></svg>").ok);
  EXPECT_FALSE(ParseXml("<svg><g></g>").ok);
  EXPECT_FALSE(ParseXml("<svg>a & b</svg>").ok);
  EXPECT_FALSE(ParseXml("<svg x=1></svg>").ok);
  EXPECT_FALSE(ParseXml("<svg x=\"a<b\"></svg>").ok);
  EXPECT_FALSE(ParseXml("<svg></svg><svg></svg>").ok);
  EXPECT_FALSE(ParseXml("<svg a=\"1\" a=\"2\"></svg>").ok);
}

}  // namespace
}  // namespace figures
