#include "client/report/svg_plot.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "tests/testutil.h"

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
  // With a fixed number of decimals, as one axis's ticks need.
  EXPECT_EQ(FormatTick(1000.5, 1), "1,000.5");
  EXPECT_EQ(FormatTick(999, 1), "999.0");
  EXPECT_EQ(FormatTick(-25000, 0), "-25,000");
  EXPECT_EQ(FormatTick(-0.01, 1), "0.0");  // no "-0.0"
  EXPECT_EQ(FormatTick(-1234567.25, 2), "-1,234,567.25");
}

TEST(SvgPlotTest, TickDecimalsAreTheFewestThatWriteEveryTick) {
  EXPECT_EQ(TickDecimals(NiceTicks(999, 1001, 6)), 1);  // 999.0, 999.5, ... 1,001.0
  EXPECT_EQ(TickDecimals({0, 5000, 10000}), 0);
  EXPECT_EQ(TickDecimals({0.25, 0.5, 0.75}), 2);
  EXPECT_EQ(TickDecimals({0.2, 0.4, 0.6}), 1);
  EXPECT_EQ(TickDecimals({3}), -1);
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

// The points of the first <path class="series"> in `svg`, decoded from its "M x,y l dx,dy ..."
// data.
std::vector<ScreenPoint> PathPoints(const std::string& svg) {
  std::vector<ScreenPoint> pts;
  const size_t at = svg.find("class=\"series\" d=\"");
  if (at == std::string::npos) return pts;
  std::istringstream in(svg.substr(at + 18, svg.find('"', at + 18) - at - 18));
  char c = 0;
  double x = 0, y = 0;
  in >> c >> x >> c >> y >> c;  // "M" x "," y "l"
  pts.push_back({x, y});
  for (double dx, dy; in >> dx >> c >> dy;) pts.push_back({x += dx, y += dy});
  return pts;
}

// The plot area: the nested <svg> that clips the data (x, y, width, height).
struct Area {
  double x = -1, y = -1, width = -1, height = -1;
};
Area PlotArea(const std::string& svg) {
  Area a;
  const size_t at = svg.find("<svg x=\"");
  if (at == std::string::npos) return a;
  std::sscanf(svg.c_str() + at, "<svg x=\"%lf\" y=\"%lf\" width=\"%lf\" height=\"%lf\"", &a.x, &a.y,
              &a.width, &a.height);
  return a;
}

// The x where each y tick's label ends (its text-anchor="end" position).
std::vector<double> TickLabelEnds(const std::string& svg) {
  std::vector<double> ends;
  for (size_t at = svg.find("\" text-anchor=\"end\""); at != std::string::npos;
       at = svg.find("\" text-anchor=\"end\"", at + 1)) {
    const size_t x = svg.rfind("<text x=\"", at);
    ends.push_back(std::stod(svg.substr(x + 9)));
  }
  return ends;
}

TEST(SvgPlotTest, PixelReduceKeepsEachColumnsExtremesAndBothEnds) {
  // 5,000 episodes across 800 pixels, flat at 100 but for a one-episode spike at 1,234 (an index
  // an even decimation to 1,500 points skips) and a dip at 4,001.
  std::vector<ScreenPoint> line;
  for (int i = 0; i < 5000; ++i) {
    const double y = i == 1234 ? 20.0 : i == 4001 ? 180.0 : 100.0;
    line.push_back({60 + i * 800.0 / 5000, y});
  }
  const std::vector<ScreenPoint> out = PixelReduce(line);
  EXPECT_LE(out.size(), 2 * 801u);
  EXPECT_EQ(out.front().x, line.front().x);
  EXPECT_EQ(out.back().x, line.back().x);
  const auto lowest =
      std::min_element(out.begin(), out.end(), [](auto& a, auto& b) { return a.y < b.y; });
  const auto highest =
      std::max_element(out.begin(), out.end(), [](auto& a, auto& b) { return a.y < b.y; });
  EXPECT_EQ(lowest->y, 20.0);
  EXPECT_DOUBLE_EQ(lowest->x, line[1234].x);
  EXPECT_EQ(highest->y, 180.0);
  EXPECT_TRUE(std::is_sorted(out.begin(), out.end(), [](auto& a, auto& b) { return a.x < b.x; }));
  // A flat line needs one point per column.
  std::vector<ScreenPoint> flat;
  for (int i = 0; i < 5000; ++i) flat.push_back({60 + i * 800.0 / 5000, 50.0 + (i % 2) * 0.1});
  EXPECT_LE(PixelReduce(flat).size(), 802u);
  EXPECT_EQ(PixelReduce({{1, 2}}).size(), 1u);
}

TEST(SvgPlotTest, PathDataStepsInTenthsWithoutDrift) {
  EXPECT_EQ(PathData({{70, 34.25}, {71.3, 30}, {71.3, 40.05}}), "M70,34.3l1.3,-4.3 0,10.1");
  EXPECT_EQ(PathData({{5, 5}}), "M5,5l0,0");
  // A thousand steps of a third of a pixel end where the last point is, to the tenth.
  std::vector<ScreenPoint> pts;
  for (int i = 0; i <= 1000; ++i) pts.push_back({i / 3.0, 0});
  std::istringstream in(PathData(pts));
  char c;
  double x, y, total = 0;
  in >> c >> x >> c >> y >> c;
  for (double dx, dy; in >> dx >> c >> dy;) total += dx;
  EXPECT_NEAR(x + total, 1000 / 3.0, 0.05 + 1e-9);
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

TEST(SvgPlotTest, TicksOfOneAxisShareTheirDecimalsAndWideOnesMoveThePlotRight) {
  Plot p("steps", "episode", "steps");
  // Flat: the axis spans a tenth either side, with round ticks (not 99,999.5 and 100,000.5).
  p.AddLine({0, 10}, {100000, 100000}, "#000", 1, 1);
  const std::string svg = p.Svg();
  EXPECT_NE(svg.find(">100,000<"), std::string::npos);
  EXPECT_NE(svg.find(">95,000<"), std::string::npos);
  EXPECT_EQ(svg.find(".5<"), std::string::npos);
  EXPECT_EQ(svg.find(">100000<"), std::string::npos);
  // Wider tick text than a plot of small numbers has: the plot area starts further right, the
  // line starts on its edge, and every tick label ends left of it.
  Plot narrow("steps", "episode", "steps");
  narrow.AddLine({0, 10}, {1, 2}, "#000", 1, 1);
  const Area wide_area = PlotArea(svg), narrow_area = PlotArea(narrow.Svg());
  EXPECT_GT(wide_area.x, narrow_area.x);
  EXPECT_EQ(wide_area.x + wide_area.width, narrow_area.x + narrow_area.width);  // same right edge
  const std::vector<ScreenPoint> drawn = PathPoints(svg);
  ASSERT_EQ(drawn.size(), 2u);
  EXPECT_EQ(drawn[0].x, wide_area.x);
  const std::vector<double> ends = TickLabelEnds(svg);
  ASSERT_FALSE(ends.empty());
  for (const double end : ends) EXPECT_LT(end, wide_area.x);
}

TEST(SvgPlotTest, EmptyPlotSaysSoAndZoomHidesPointsOutside) {
  EXPECT_NE(Plot("t", "x", "y").Svg().find("no data"), std::string::npos);
  Plot zoom("t", "x", "y");
  zoom.AddLine({0, 500, 1000}, {-1000, -200, -150}, "#000", 1, 1);
  zoom.SetXRange(500, 1000);
  const std::string svg = zoom.Svg();
  EXPECT_NE(svg.find(">500<"), std::string::npos);  // the axis starts at the zoom
  // Only the two points inside the range are drawn: a move and one relative step.
  const std::vector<ScreenPoint> drawn = PathPoints(svg);
  ASSERT_EQ(drawn.size(), 2u);
  const Area area = PlotArea(svg);
  EXPECT_EQ(drawn[0].x, area.x);               // episode 500 on the left edge of the plot area
  EXPECT_EQ(drawn[1].x, area.x + area.width);  // episode 1000 on the right edge
}

}  // namespace
}  // namespace mcsweep

namespace mcsweep {
namespace {

using test::Count;

TEST(SvgPlotTest, ShortNumbersKeepShortValuesAndShortenLongDraws) {
  EXPECT_EQ(ShortNumber(0.25), "0.25");
  EXPECT_EQ(ShortNumber(1000), "1000");
  EXPECT_EQ(ShortNumber(1e-05), "1e-5");
  EXPECT_EQ(ShortNumber(2e+20), "2e20");
  EXPECT_EQ(ShortNumber(0.00014713837050964206), "1.47e-4");
  EXPECT_EQ(ShortNumber(0.014713837050964206), "0.0147");
  EXPECT_EQ(ShortNumber(12.345678901), "12.3");
  EXPECT_EQ(ShortNumber(-1234.5678901), "-1235");
  EXPECT_EQ(ShortNumber(9.99999e-5 + 1e-12), "1.00e-4");
}

TEST(SvgPlotTest, LogTicksArePowersOfTenOrTheirMultiplesOverFewDecades) {
  EXPECT_EQ(LogTicks(1e-5, 0.2), (std::vector<double>{1e-5, 1e-4, 1e-3, 1e-2, 1e-1}));
  EXPECT_EQ(LogTicks(0.01, 0.6), (std::vector<double>{0.01, 0.02, 0.05, 0.1, 0.2, 0.5}));
  EXPECT_TRUE(LogTicks(0, 1).empty());
}

TEST(SvgPlotTest, ContextLinesDoNotStretchTheAxisAndTheNoteSaysWhatIsCutOff) {
  Plot p("reward", "episode", "total reward");
  p.AddLine({0, 10}, {-200, -150}, "#000", 2, 1);                              // a mean
  p.AddLine({0, 10}, {-25000, -160}, "#000", 0.6, 0.2, "", "", Fit::kContext);  // a collapsed run
  p.AddLine({0, 10}, {-190, -155}, "#000", 0.6, 0.2, "", "", Fit::kContext);    // inside
  const Plot::Clipped cut = p.ClippedLines();
  EXPECT_EQ(cut.lines, 3);
  EXPECT_EQ(cut.below, 1);
  EXPECT_EQ(cut.above, 0);
  EXPECT_EQ(cut.lowest, -25000);
  const std::string svg = p.Svg();
  EXPECT_EQ(svg.find(">-25,000<"), std::string::npos) << "the axis is the means'";
  EXPECT_NE(svg.find(">-200<"), std::string::npos);
  p.SetNote("cut off");
  EXPECT_NE(p.Svg().find("font-size=\"11\" fill=\"#666\">cut off</text>"), std::string::npos);
  // Only context: it sets the axes after all.
  Plot only("reward", "episode", "total reward");
  only.AddLine({0, 10}, {-25000, -160}, "#000", 0.6, 0.2, "", "", Fit::kContext);
  EXPECT_NE(only.Svg().find(">-25,000<"), std::string::npos);
}

TEST(SvgPlotTest, ALogAxisTicksDecadesAndAnIntervalIsDrawnAsGiven) {
  Plot p("score", "lr (log scale)", "score");
  p.SetXLog();
  p.AddInterval(1e-4, -100, -120, -90, "#000");
  p.AddInterval(1e-2, -110, -130, -100, "#000");
  p.AddInterval(-1, -50, -60, -40, "#000");  // not on a log axis: not drawn, nor in the range
  const std::string svg = p.Svg();
  for (const char* tick : {">1e-4<", ">0.001<", ">0.01<"}) {
    EXPECT_NE(svg.find(tick), std::string::npos) << tick << "\n" << svg;
  }
  EXPECT_EQ(Count(svg, "class=\"point\""), 2u);
  EXPECT_EQ(svg.find(">-50<"), std::string::npos);
}

TEST(SvgPlotTest, CategoryLabelsTooWideForTheirPlaceAreThinnedNotOverlapped) {
  Plot p("score", "policy", "score");
  std::vector<std::string> names;
  for (int i = 0; i < 40; ++i) names.push_back("category-" + std::to_string(i));
  p.SetXCategories(names);
  for (int i = 0; i < 40; ++i) p.AddPoint(i, -i, 0, "#000");
  const std::string svg = p.Svg();
  EXPECT_NE(svg.find(">category-0<"), std::string::npos);
  EXPECT_LT(Count(svg, ">category-"), 40u);
  EXPECT_GT(Count(svg, ">category-"), 4u);
}

}  // namespace
}  // namespace mcsweep
