#include "client/svg_plot.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace mcsweep {
namespace {

TEST(SvgPlotTest, NiceTicksAreRoundAndInside) {
  EXPECT_EQ(NiceTicks(0, 5000, 5), (std::vector<double>{0, 1000, 2000, 3000, 4000, 5000}));
  EXPECT_EQ(NiceTicks(-25000, -100, 5),
            (std::vector<double>{-25000, -20000, -15000, -10000, -5000}));
  EXPECT_EQ(NiceTicks(0.01, 1.0, 4), (std::vector<double>{0.2, 0.4, 0.6, 0.8, 1.0}));
  const auto t = NiceTicks(-3.7, 12.2, 6);
  for (const double v : t) {
    EXPECT_GE(v, -3.7);
    EXPECT_LE(v, 12.2);
  }
  EXPECT_EQ(NiceTicks(3, 3), (std::vector<double>{3}));
}

TEST(SvgPlotTest, TickTextGroupsThousands) {
  EXPECT_EQ(FormatTick(-25000), "-25,000");
  EXPECT_EQ(FormatTick(1000000), "1,000,000");
  EXPECT_EQ(FormatTick(0.25), "0.25");
  EXPECT_EQ(FormatTick(0), "0");
}

TEST(SvgPlotTest, ScaleMapsDomainOntoRangeAndInverts) {
  const LinearScale s{0, 10, 100, 200};
  EXPECT_DOUBLE_EQ(s(0), 100);
  EXPECT_DOUBLE_EQ(s(5), 150);
  const LinearScale y{-200, 0, 300, 0};  // SVG y grows downwards
  EXPECT_DOUBLE_EQ(y(0), 0);
  EXPECT_DOUBLE_EQ(y(-200), 300);
  EXPECT_DOUBLE_EQ((LinearScale{3, 3, 0, 10})(3), 5);
}

TEST(SvgPlotTest, DecimateKeepsBothEnds) {
  const auto idx = Decimate(5000, 1000);
  ASSERT_EQ(idx.size(), 1000u);
  EXPECT_EQ(idx.front(), 0u);
  EXPECT_EQ(idx.back(), 4999u);
  EXPECT_EQ(Decimate(3, 1000).size(), 3u);
}

TEST(SvgPlotTest, RendersSeriesBandsPointsLegendAndEscapes) {
  Plot p("Reward <per> episode", "episode", "reward");
  p.AddBand({0, 1, 2}, {-3, -2, -1}, {-1, 0, 1}, "#1f77b4");
  p.AddLine({0, 1, 2}, {-2, -1, 0}, "#1f77b4", 2, 1, "alpha = 0.5");
  p.AddPoint(1, -1, 0.5, "#d62728");
  const std::string svg = p.Svg();
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("class=\"series\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"band\""), std::string::npos);
  EXPECT_NE(svg.find("class=\"point\""), std::string::npos);
  EXPECT_NE(svg.find("alpha = 0.5"), std::string::npos);
  EXPECT_NE(svg.find("Reward &lt;per&gt; episode"), std::string::npos);
}

TEST(SvgPlotTest, EmptyPlotSaysSoAndZoomHidesPointsOutside) {
  EXPECT_NE(Plot("t", "x", "y").Svg().find("no data"), std::string::npos);
  Plot zoom("t", "x", "y");
  zoom.AddLine({0, 500, 1000}, {-1000, -200, -150}, "#000", 1, 1);
  zoom.SetXRange(500, 1000);
  const std::string svg = zoom.Svg();
  EXPECT_NE(svg.find(">500<"), std::string::npos);  // the axis starts at the zoom
  // Only the two points inside the range are drawn.
  const size_t pts = svg.find("points=\"");
  const std::string points = svg.substr(pts, svg.find('"', pts + 8) - pts);
  EXPECT_EQ(std::count(points.begin(), points.end(), ','), 2);
}

}  // namespace
}  // namespace mcsweep
