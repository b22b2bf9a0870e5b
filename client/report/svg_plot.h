// Plots as inline SVG for the HTML report: linear or log x scales, "nice" ticks, line series,
// shaded bands and points with error bars, axes with labels, a title, a note and a legend. Pure
// value types; safe from any thread.
#ifndef MCSWEEP_CLIENT_REPORT_SVG_PLOT_H_
#define MCSWEEP_CLIENT_REPORT_SVG_PLOT_H_

#include <cmath>
#include <string>
#include <vector>

namespace mcsweep {

// `s` with <, >, & and " as entities: safe as XML or HTML text and in quoted attributes.
std::string EscapeXml(const std::string& s);

// About `target` tick values covering [lo, hi], at multiples of 1, 2 or 5 x 10^k, all inside.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

// Tick text with thousands separators: with `decimals` >= 0 that many ("1,000.5" at 1), else
// integers as such ("-25,000") and others in shortest form ("0.25").
std::string FormatTick(double v, int decimals = -1);

// A value for a label or a legend, short: "0.25" and "1000" as they are, but a draw such as
// 0.00014713837050964206 as "1.47e-4" (three significant digits once the shortest exact form
// needs more than six).
std::string ShortNumber(double v);

// Ticks for a log axis over [lo, hi] (both > 0): the powers of ten inside, with 2 and 5 times
// them when fewer than three powers fall inside.
std::vector<double> LogTicks(double lo, double hi);

// The decimals that tell ticks apart: those of their step (0.5 -> 1, 5,000 -> 0); -1 for fewer
// than two ticks.
int TickDecimals(const std::vector<double>& ticks);

// Maps [d0, d1] onto [r0, r1]; a zero-width domain maps to the middle of the range.
struct LinearScale {
  double d0, d1, r0, r1;
  double operator()(double v) const;
};

// A point in SVG user units (pixels on screen).
struct ScreenPoint {
  double x, y;
};

// A line's points, in x order, reduced to what a pixel grid can show: in each one-pixel column,
// only its lowest and highest points in their original order (one when they are less than half a
// pixel apart), and the line's first and last points. Unlike an even decimation a one-episode
// spike survives, and the size of a line is bounded by the plot's width, not the episode count.
std::vector<ScreenPoint> PixelReduce(const std::vector<ScreenPoint>& points);

// SVG path data through `points`: "M" at the first, then relative steps at a tenth of a pixel,
// rounded from absolute positions so the error never accumulates.
std::string PathData(const std::vector<ScreenPoint>& points);

// A categorical palette that stays distinguishable in print.
const std::string& PaletteColor(size_t i);

// Whether something drawn sets the axes' ranges (kAxes) or is drawn within them, cut off at
// their edges (kContext: each run faint under the means, say).
enum class Fit { kAxes, kContext };

class Plot {
 public:
  Plot(std::string title, std::string x_label, std::string y_label, int width = 880,
       int height = 340);

  // `tooltip`, when given, is shown on hovering the line (an SVG <title>, no script).
  void AddLine(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
               double width, double opacity, const std::string& legend = "",
               const std::string& tooltip = "", Fit fit = Fit::kAxes);
  void AddBand(const std::vector<double>& x, const std::vector<double>& lo,
               const std::vector<double>& hi, const std::string& color, double opacity = 0.18);
  // A point with an error bar of +-err; `offset_px` moves it sideways on screen (to set points
  // that share an x side by side).
  void AddPoint(double x, double y, double err, const std::string& color,
                const std::string& legend = "", double offset_px = 0,
                const std::string& tooltip = "", Fit fit = Fit::kAxes);
  // A point whose bar runs from `lo` to `hi` (an interval cut to what the values can be).
  void AddInterval(double x, double y, double lo, double hi, const std::string& color,
                   const std::string& legend = "", double offset_px = 0,
                   const std::string& tooltip = "");
  // Shows only x in [lo, hi] (a zoom); by default the data decide.
  void SetXRange(double lo, double hi);
  // Labels for integer x positions 0, 1, ... (a categorical axis).
  void SetXCategories(std::vector<std::string> names);
  // A log10 x axis (values <= 0 are not drawn).
  void SetXLog();
  // A log y axis of the values' size, for data all <= -1 (ticks -100, -1,000, ...) or all >= 1:
  // what spans decades (an untrained agent's -25,000 and a trained one's -150) all shows.
  // Values between -1 and 1 are drawn at 1's place.
  void SetYLogMagnitude() { y_log_ = true; }
  // A line of small print under the title (what the axes leave out, say).
  void SetNote(std::string note) { note_ = std::move(note); }
  // The y axis fits the lines (Fit::kAxes) from x on only: a moving average's first, noisy
  // episodes then do not decide it.
  void SetYFitFrom(double x) {
    y_fit_from_ = x;
    y_fit_from_set_ = true;
  }
  // How many lines go below and above the y axis (of how many), and the lowest and highest
  // value among them; computed with the frame.
  struct Clipped {
    int below = 0, above = 0, lines = 0;
    double lowest = 0, highest = 0;
  };
  Clipped ClippedLines() const;

  std::string Svg() const;

 private:
  struct Line {
    std::vector<double> x, y;
    std::string color;
    double width, opacity;
    std::string tooltip;
    Fit fit;
  };
  struct BandData {
    std::vector<double> x, lo, hi;
    std::string color;
    double opacity;
  };
  struct Point {
    double x, y, lo, hi, offset_px;
    std::string color, tooltip;
    Fit fit;
  };
  // Where things go: the data's ranges, the y ticks, the left margin they need, the scales.
  struct Frame {
    bool no_data = true;
    double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
    std::vector<double> y_ticks;
    int y_decimals = -1;
    int left = 0;
    LinearScale sx{0, 0, 0, 0}, sy{0, 0, 0, 0};
  };
  // The legend under the plot, in columns as wide as its longest entry.
  struct LegendGrid {
    int column_width = 0, columns = 1, rows = 0;
  };

  bool Visible(double x) const {
    return (!x_fixed_ || (x >= x_lo_ && x <= x_hi_)) && (!x_log_ || x > 0);
  }
  // x on the axis: itself, or its log10 on a log axis.
  double AxisX(double x) const { return x_log_ ? std::log10(x) : x; }
  // y on the axis: itself, or on a log-size axis the log10 of its size, negative for negative y.
  double AxisY(double y) const {
    if (!y_log_) return y;
    const double size = std::log10(std::max(1.0, std::abs(y)));
    return y < 0 ? -size : size;
  }
  Frame MakeFrame() const;
  // The range of what decides the axes, in axis coordinates, before any padding.
  struct Extent {
    double xmin, xmax, ymin, ymax;
  };
  Extent DataExtent() const;
  // The y axis's ticks (of f->ymin to f->ymax) and the room left of it for their text.
  void SetYTicks(Frame* f) const;
  LegendGrid MakeLegendGrid(int left) const;
  std::string AxesSvg(const Frame& f) const;
  std::string DataSvg(const Frame& f) const;
  std::string LegendSvg(const Frame& f, const LegendGrid& g) const;

  std::string title_, x_label_, y_label_;
  int width_, height_;
  std::vector<Line> lines_;
  std::vector<BandData> bands_;
  std::vector<Point> points_;
  std::vector<std::pair<std::string, std::string>> legend_;  // (color, text)
  bool x_fixed_ = false;
  double x_lo_ = 0, x_hi_ = 0;
  std::vector<std::string> categories_;
  bool x_log_ = false;
  bool y_log_ = false;
  bool y_fit_from_set_ = false;
  double y_fit_from_ = 0;
  std::string note_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_SVG_PLOT_H_
