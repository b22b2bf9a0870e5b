#include "client/report/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/text.h"

namespace mcsweep {
namespace {

std::string Num(double v) { return fmt::format("{:.1f}", v); }

// Ends an element's start tag: self-closed, or holding a <title> shown on hover.
std::string Closing(const std::string& element, const std::string& tooltip) {
  if (tooltip.empty()) return "/>\n";
  return "><title>" + EscapeXml(tooltip) + "</title></" + element + ">\n";
}

constexpr int kMinLeft = 70, kRight = 20, kTop = 34, kBottom = 46;

}  // namespace

std::string EscapeXml(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  // Heckbert's "nice numbers": the 1, 2, 5 or 10 closest to the raw step.
  const double ratio = raw / magnitude;
  const double step = magnitude * (ratio < 1.5 ? 1 : ratio < 3 ? 2 : ratio < 7 ? 5 : 10);
  // Each tick as k * step rounded to the step's decimals, so 3 x 0.2 is 0.6, not 0.6000000001.
  const double decimals = std::pow(10.0, std::max(0.0, -std::floor(std::log10(step))));
  std::vector<double> ticks;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first; k * step <= hi + step * 1e-9 && ticks.size() <= 100; k += 1) {
    const double t = std::round(k * step * decimals) / decimals;
    ticks.push_back(t == 0 ? 0.0 : t);
  }
  return ticks;
}

std::string FormatTick(double v, int decimals) {
  if (decimals < 0) {
    if (std::abs(v - std::round(v)) < 1e-9) return FormatTick(v, 0);
    return fmt::format("{:.6g}", v);
  }
  if (!std::isfinite(v) || std::abs(v) >= 1e15) return std::to_string(v);
  const std::string text = fmt::format("{:.{}f}", std::abs(v), decimals);
  const size_t point = text.find('.');
  std::string digits = text.substr(0, point),
              fraction = point == std::string::npos ? "" : text.substr(point);
  for (int i = static_cast<int>(digits.size()) - 3; i > 0; i -= 3) digits.insert(i, ",");
  const bool zero = text.find_first_not_of("0.") == std::string::npos;
  return (v < 0 && !zero ? "-" : "") + digits + fraction;
}

std::string ShortNumber(double v) {
  std::string exact = FormatDouble(v);
  if (!std::isfinite(v) || v == 0) return exact;
  // "1e-05" as "1e-5", like the shortened forms.
  for (const std::string from : {"e-0", "e+0", "e+"}) {
    if (const size_t at = exact.find(from); at != std::string::npos) {
      exact.replace(at, from.size(), from[1] == '-' ? "e-" : "e");
    }
  }
  int significant = 0;
  bool leading = true;
  for (const char c : exact) {
    if (c == 'e') break;
    if (c < '0' || c > '9') continue;
    if (c != '0') leading = false;
    if (!leading) ++significant;
  }
  if (significant <= 6) return exact;
  const int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  if (e < -3 || e >= 6) {
    std::string mantissa = fmt::format("{:.2f}", v / std::pow(10.0, e));
    // Rounding may carry into a new digit (9.996e-5 -> "10.00"): one power up.
    if (mantissa == "10.00" || mantissa == "-10.00") {
      return fmt::format("{}e{}", v < 0 ? "-1.00" : "1.00", e + 1);
    }
    return fmt::format("{}e{}", mantissa, e);
  }
  return e >= 3 ? fmt::format("{:.0f}", v) : fmt::format("{:.3g}", v);
}

std::vector<double> LogTicks(double lo, double hi) {
  if (!(lo > 0) || !(hi > 0) || !std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (hi < lo) std::swap(lo, hi);
  const int first = static_cast<int>(std::floor(std::log10(lo))),
            last = static_cast<int>(std::ceil(std::log10(hi)));
  std::vector<double> powers, all;
  for (int k = first; k <= last && k - first <= 60; ++k) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double t = m * std::pow(10.0, k);
      if (t < lo * (1 - 1e-9) || t > hi * (1 + 1e-9)) continue;
      all.push_back(t);
      if (m == 1.0) powers.push_back(t);
    }
  }
  return powers.size() >= 3 ? powers : all;
}

int TickDecimals(const std::vector<double>& ticks) {
  if (ticks.size() < 2) return -1;
  const double step = std::abs(ticks[1] - ticks[0]);
  if (step <= 0 || !std::isfinite(step)) return -1;
  // The fewest decimals that write every tick exactly (steps are 1, 2 or 5 x 10^k, but a tick
  // need not be a multiple of its step's power of ten: 0.25 with a step of 0.25).
  for (int decimals = 0; decimals <= 9; ++decimals) {
    const double scale = std::pow(10.0, decimals);
    const bool exact = std::all_of(ticks.begin(), ticks.end(), [&](double t) {
      return std::abs(t * scale - std::round(t * scale)) <
             1e-6 * std::max(1.0, std::abs(t * scale));
    });
    if (exact) return decimals;
  }
  return -1;
}

double LinearScale::operator()(double v) const {
  if (d1 == d0) return (r0 + r1) / 2;
  return r0 + (v - d0) * (r1 - r0) / (d1 - d0);
}

std::vector<ScreenPoint> PixelReduce(const std::vector<ScreenPoint>& points) {
  if (points.size() <= 2) return points;
  std::vector<ScreenPoint> out{points.front()};
  const size_t end = points.size() - 1;  // the last point is added after the columns
  for (size_t begin = 1; begin < end;) {
    const double column = std::floor(points[begin].x);
    size_t lowest = begin, highest = begin, i = begin;
    for (; i < end && std::floor(points[i].x) == column; ++i) {
      if (points[i].y < points[lowest].y) lowest = i;
      if (points[i].y > points[highest].y) highest = i;
    }
    if (points[highest].y - points[lowest].y < 0.5) {
      out.push_back(points[lowest]);
    } else {
      out.push_back(points[std::min(lowest, highest)]);
      out.push_back(points[std::max(lowest, highest)]);
    }
    begin = i;
  }
  out.push_back(points.back());
  return out;
}

std::string PathData(const std::vector<ScreenPoint>& points) {
  // Tenths of a pixel as text: 13 -> "1.3", -3 -> "-0.3", 20 -> "2".
  auto tenths = [](long long v) {
    const long long a = v < 0 ? -v : v;
    std::string s = (v < 0 ? "-" : "") + std::to_string(a / 10);
    if (a % 10 != 0) s += "." + std::to_string(a % 10);
    return s;
  };
  std::string d;
  long long px = 0, py = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    const long long x = std::llround(points[i].x * 10), y = std::llround(points[i].y * 10);
    if (i == 0) {
      d = "M" + tenths(x) + "," + tenths(y) + "l";
    } else {
      if (i > 1) d += ' ';
      d += tenths(x - px) + "," + tenths(y - py);
    }
    px = x;
    py = y;
  }
  if (points.size() == 1) d += "0,0";  // a lone point still draws, as a round cap
  return d;
}

const std::string& PaletteColor(size_t i) {
  static const std::vector<std::string> kColors = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                   "#9467bd", "#8c564b", "#e377c2", "#17becf",
                                                   "#7f7f7f", "#bcbd22"};
  return kColors[i % kColors.size()];
}

Plot::Plot(std::string title, std::string x_label, std::string y_label, int width, int height)
    : title_(std::move(title)),
      x_label_(std::move(x_label)),
      y_label_(std::move(y_label)),
      width_(width),
      height_(height) {}

void Plot::AddLine(const std::vector<double>& x, const std::vector<double>& y,
                   const std::string& color, double width, double opacity,
                   const std::string& legend, const std::string& tooltip, Fit fit) {
  lines_.push_back({x, y, color, width, opacity, tooltip, fit});
  if (!legend.empty()) legend_.emplace_back(color, legend);
}

void Plot::AddBand(const std::vector<double>& x, const std::vector<double>& lo,
                   const std::vector<double>& hi, const std::string& color, double opacity) {
  bands_.push_back({x, lo, hi, color, opacity});
}

void Plot::AddPoint(double x, double y, double err, const std::string& color,
                    const std::string& legend, double offset_px, const std::string& tooltip,
                    Fit fit) {
  const double e = std::isfinite(err) ? err : 0;
  points_.push_back({x, y, y - e, y + e, offset_px, color, tooltip, fit});
  if (!legend.empty()) legend_.emplace_back(color, legend);
}

void Plot::AddInterval(double x, double y, double lo, double hi, const std::string& color,
                       const std::string& legend, double offset_px, const std::string& tooltip) {
  points_.push_back({x, y, std::isfinite(lo) ? lo : y, std::isfinite(hi) ? hi : y, offset_px,
                     color, tooltip, Fit::kAxes});
  if (!legend.empty()) legend_.emplace_back(color, legend);
}

void Plot::SetXLog() { x_log_ = true; }

Plot::Clipped Plot::ClippedLines() const {
  const Frame f = MakeFrame();
  Clipped c;
  bool any = false;
  for (const Line& l : lines_) {
    ++c.lines;
    bool below = false, above = false;
    for (size_t i = 0; i < l.x.size(); ++i) {
      if (!Visible(l.x[i]) || !std::isfinite(l.y[i])) continue;
      below = below || AxisY(l.y[i]) < f.ymin;
      above = above || AxisY(l.y[i]) > f.ymax;
      c.lowest = any ? std::min(c.lowest, l.y[i]) : l.y[i];
      c.highest = any ? std::max(c.highest, l.y[i]) : l.y[i];
      any = true;
    }
    c.below += below ? 1 : 0;
    c.above += above ? 1 : 0;
  }
  return c;
}

void Plot::SetXRange(double lo, double hi) {
  x_fixed_ = true;
  x_lo_ = lo;
  x_hi_ = hi;
}

void Plot::SetXCategories(std::vector<std::string> names) { categories_ = std::move(names); }

Plot::Extent Plot::DataExtent() const {
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  auto take = [&](double data_x, double y) {
    if (!std::isfinite(data_x) || !std::isfinite(y) || !Visible(data_x)) return;
    const double x = AxisX(data_x), ay = AxisY(y);
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, ay);
    ymax = std::max(ymax, ay);
  };
  for (const Line& l : lines_) {
    if (l.fit != Fit::kAxes) continue;
    for (size_t i = 0; i < l.x.size(); ++i) {
      if (y_fit_from_set_ && l.x[i] < y_fit_from_) {
        // Still spans the x axis, but does not decide the y one.
        if (Visible(l.x[i]) && std::isfinite(l.x[i])) {
          xmin = std::min(xmin, AxisX(l.x[i]));
          xmax = std::max(xmax, AxisX(l.x[i]));
        }
        continue;
      }
      take(l.x[i], l.y[i]);
    }
  }
  const bool framed = std::any_of(lines_.begin(), lines_.end(),
                                  [](const Line& l) { return l.fit == Fit::kAxes; }) ||
                      std::any_of(points_.begin(), points_.end(),
                                  [](const Point& p) { return p.fit == Fit::kAxes; });
  // Context lines do not stretch the axes either, unless there is nothing else or the axis is
  // logarithmic (it has room for every decade); those near the framed range (within half its
  // height) widen it to hold them, so only the far ones are cut off.
  if (!framed || y_log_) {
    for (const Line& l : lines_)
      for (size_t i = 0; i < l.x.size(); ++i) take(l.x[i], l.y[i]);
  } else if (std::isfinite(ymin)) {
    const double reach = std::max(ymax - ymin, 1e-9) * 0.5;
    const double lo = ymin - reach, hi = ymax + reach;
    for (const Line& l : lines_) {
      if (l.fit != Fit::kContext) continue;
      for (size_t i = 0; i < l.x.size(); ++i) {
        if (!Visible(l.x[i]) || !std::isfinite(l.y[i])) continue;
        const double y = AxisY(l.y[i]);
        if (y >= lo && y <= hi) {
          ymin = std::min(ymin, y);
          ymax = std::max(ymax, y);
        }
      }
    }
  }
  // Bands do not stretch the axes (a wide interval is clipped rather than squashing the lines),
  // unless there is nothing else.
  if (lines_.empty() && points_.empty()) {
    for (const BandData& b : bands_)
      for (size_t i = 0; i < b.x.size(); ++i) {
        take(b.x[i], b.lo[i]);
        take(b.x[i], b.hi[i]);
      }
  }
  for (const Point& p : points_) {
    if (p.fit != Fit::kAxes && framed) continue;
    take(p.x, p.lo);
    take(p.x, p.hi);
    take(p.x, p.y);
  }
  if (x_fixed_) {
    xmin = AxisX(x_lo_);
    xmax = AxisX(x_hi_);
  }
  return {xmin, xmax, ymin, ymax};
}

void Plot::SetYTicks(Frame* frame) const {
  Frame& f = *frame;
  const double ymin = f.ymin, ymax = f.ymax;
  if (y_log_) {
    // Ticks in data units at the powers of ten (and 2 and 5 times them) the axis spans.
    const auto data = [](double a) { return a < 0 ? -std::pow(10.0, -a) : std::pow(10.0, a); };
    const double lo = data(ymin), hi = data(ymax);
    if (hi <= -1) {
      for (const double t : LogTicks(-hi, -lo)) f.y_ticks.insert(f.y_ticks.begin(), -t);
    } else {
      f.y_ticks = LogTicks(std::max(1.0, lo), std::max(1.0, hi));
    }
    f.y_decimals = 0;
  } else {
    f.y_ticks = NiceTicks(ymin, ymax, 6);
    f.y_decimals = TickDecimals(f.y_ticks);
  }
  // Room on the left for the widest tick text (about 7 px a character) and the axis label.
  size_t widest = 0;
  for (const double t : f.y_ticks) widest = std::max(widest, FormatTick(t, f.y_decimals).size());
  f.left = std::max(kMinLeft, 30 + 7 * static_cast<int>(widest));
}

Plot::Frame Plot::MakeFrame() const {
  Frame f;
  auto [xmin, xmax, ymin, ymax] = DataExtent();
  f.left = kMinLeft;
  f.no_data = !std::isfinite(xmin) || !std::isfinite(ymin);
  if (f.no_data) return f;
  if (categories_.size() > 0) {
    xmin = -0.5;
    xmax = static_cast<double>(categories_.size()) - 0.5;
  } else if (!points_.empty() && !x_fixed_) {
    // Points keep clear of the axes.
    const double xpad = xmax > xmin ? (xmax - xmin) * 0.05 : 0.5;
    xmin -= xpad;
    xmax += xpad;
  }
  if (ymax == ymin && y_log_) {
    ymin -= 0.1;
    ymax += 0.1;
  } else if (ymax == ymin) {
    // Flat data: a tenth of its size either side (at least 1), so the ticks are round numbers
    // around it (-1,100 to -900 for -1,000) rather than half-steps.
    const double half = std::max(1.0, std::abs(ymin) * 0.1);
    ymin -= half;
    ymax += half;
  }
  const double pad = (ymax - ymin) * 0.04;
  ymin -= pad;
  ymax += pad;
  f.xmin = xmin;
  f.xmax = xmax;
  f.ymin = ymin;
  f.ymax = ymax;
  SetYTicks(&f);
  f.sx = {xmin, xmax, double(f.left), double(width_ - kRight)};
  f.sy = {ymin, ymax, double(height_ - kBottom), double(kTop)};
  return f;
}

Plot::LegendGrid Plot::MakeLegendGrid(int left) const {
  // About 7 px a character at 12 px sans-serif, after the swatch.
  size_t longest = 0;
  for (const auto& entry : legend_) longest = std::max(longest, entry.second.size());
  LegendGrid g;
  g.column_width = std::max(120, 17 + 7 * static_cast<int>(longest) + 16);
  g.columns = std::max(1, (width_ - left) / g.column_width);
  g.rows = (static_cast<int>(legend_.size()) + g.columns - 1) / g.columns;
  return g;
}

std::string Plot::AxesSvg(const Frame& f) const {
  const int bottom = height_ - kBottom, right = width_ - kRight;
  std::string svg = "<g class=\"axes\" stroke=\"#999\" stroke-width=\"1\">\n";
  svg += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/>\n", f.left, bottom, right,
                     bottom);
  svg += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/>\n</g>\n", f.left, kTop,
                     f.left, bottom);
  svg += "<g class=\"ticks\" fill=\"#333\">\n";
  if (!categories_.empty()) {
    // Every k-th label, so that none runs into the next (about 7 px a character).
    size_t widest = 1;
    for (const std::string& c : categories_) widest = std::max(widest, c.size());
    const double room = static_cast<double>(right - f.left) / categories_.size();
    const size_t every = std::max<size_t>(1, static_cast<size_t>(std::ceil((7.0 * widest + 8) / room)));
    for (size_t i = 0; i < categories_.size(); i += every) {
      svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                         Num(f.sx(double(i))), bottom + 16, EscapeXml(categories_[i]));
    }
  } else if (x_log_) {
    for (const double t : LogTicks(std::pow(10.0, f.xmin), std::pow(10.0, f.xmax))) {
      const std::string x = Num(f.sx(std::log10(t)));
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#999\"/><text x=\"{0}\" "
          "y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
          x, bottom, bottom + 5, bottom + 18, ShortNumber(t));
    }
  } else {
    const std::vector<double> x_ticks = NiceTicks(f.xmin, f.xmax, 8);
    const int x_decimals = TickDecimals(x_ticks);
    for (const double t : x_ticks) {
      const std::string x = Num(f.sx(t));
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#999\"/><text x=\"{0}\" "
          "y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
          x, bottom, bottom + 5, bottom + 18, FormatTick(t, x_decimals));
    }
  }
  for (const double t : f.y_ticks) {
    const std::string y = Num(f.sy(AxisY(t)));
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#eee\"/><text x=\"{3}\" "
        "y=\"{4}\" text-anchor=\"end\">{5}</text>\n",
        f.left, y, right, f.left - 6, Num(f.sy(AxisY(t)) + 4), FormatTick(t, f.y_decimals));
  }
  svg += "</g>\n";
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                     (f.left + right) / 2, height_ - 8, EscapeXml(x_label_));
  svg += fmt::format(
      "<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
      (kTop + bottom) / 2, EscapeXml(y_label_));
  return svg;
}

std::string Plot::DataSvg(const Frame& f) const {
  // Clipped to the plot area by a nested <svg> (no ids, so plots never clash in one page).
  const int plot_w = width_ - f.left - kRight, plot_h = height_ - kTop - kBottom;
  std::string svg = fmt::format(
      "<svg x=\"{0}\" y=\"{1}\" width=\"{2}\" height=\"{3}\" viewBox=\"{0} {1} {2} {3}\" "
      "overflow=\"hidden\">\n",
      f.left, kTop, plot_w, plot_h);
  auto screen = [&](const std::vector<double>& x, const std::vector<double>& y) {
    std::vector<ScreenPoint> pts;
    for (size_t i = 0; i < x.size(); ++i) {
      if (!Visible(x[i]) || !std::isfinite(y[i])) continue;
      pts.push_back({f.sx(AxisX(x[i])), f.sy(AxisY(y[i]))});
    }
    return PixelReduce(pts);
  };
  for (const BandData& b : bands_) {
    std::vector<ScreenPoint> outline = screen(b.x, b.hi);
    const std::vector<ScreenPoint> lower = screen(b.x, b.lo);
    outline.insert(outline.end(), lower.rbegin(), lower.rend());
    if (outline.empty()) continue;
    svg += fmt::format(
        "<path class=\"band\" d=\"{}Z\" fill=\"{}\" fill-opacity=\"{}%\" stroke=\"none\"/>\n",
        PathData(outline), b.color, Num(b.opacity * 100).substr(0, 4));
  }
  for (const Line& l : lines_) {
    const std::vector<ScreenPoint> pts = screen(l.x, l.y);
    if (pts.empty()) continue;
    svg += fmt::format(
        "<path class=\"series\" d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" "
        "stroke-opacity=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{}",
        PathData(pts), l.color, Num(l.width), Num(l.opacity), Closing("path", l.tooltip));
  }
  for (const Point& p : points_) {
    if (!std::isfinite(p.y) || !Visible(p.x)) continue;
    const std::string cx = Num(f.sx(AxisX(p.x)) + p.offset_px);
    if (p.hi > p.lo) {
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"{3}\" "
          "stroke-width=\"1.5\"/>\n",
          cx, Num(f.sy(AxisY(p.lo))), Num(f.sy(AxisY(p.hi))), p.color);
    }
    svg += fmt::format("<circle class=\"point\" cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{}\"{}", cx,
                       Num(f.sy(AxisY(p.y))), p.color, Closing("circle", p.tooltip));
  }
  return svg + "</svg>\n";
}

std::string Plot::LegendSvg(const Frame& f, const LegendGrid& g) const {
  constexpr int kLegendRow = 16;
  std::string svg;
  for (size_t i = 0; i < legend_.size(); ++i) {
    const int col = static_cast<int>(i) % g.columns, row = static_cast<int>(i) / g.columns;
    const int x = f.left + col * g.column_width, y = height_ + 4 + row * kLegendRow;
    svg += fmt::format(
        "<g class=\"legend\"><rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>"
        "<text x=\"{}\" y=\"{}\">{}</text></g>\n",
        x, y, legend_[i].first, x + 17, y + 10, EscapeXml(legend_[i].second));
  }
  return svg;
}

std::string Plot::Svg() const {
  const Frame frame = MakeFrame();
  // The legend goes under the plot, so no number of entries can cover the data.
  const LegendGrid grid = MakeLegendGrid(frame.left);
  const int total_height = height_ + (grid.rows > 0 ? grid.rows * 16 + 6 : 0);
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"12\">\n",
      width_, total_height);
  svg += fmt::format(
      "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"14\" "
      "font-weight=\"bold\">{}</text>\n",
      width_ / 2, EscapeXml(title_));
  if (!note_.empty()) {
    svg += fmt::format("<text x=\"{}\" y=\"30\" text-anchor=\"middle\" font-size=\"11\" "
                       "fill=\"#666\">{}</text>\n",
                       width_ / 2, EscapeXml(note_));
  }
  if (frame.no_data) {
    return svg + fmt::format(
                     "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#777\">no "
                     "data</text>\n</svg>\n",
                     width_ / 2, height_ / 2);
  }
  svg += AxesSvg(frame);
  svg += DataSvg(frame);
  svg += LegendSvg(frame, grid);
  return svg + "</svg>\n";
}

}  // namespace mcsweep
