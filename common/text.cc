#include "common/text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <map>

namespace mcsweep {

std::string FormatDouble(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, result.ptr);
}

namespace {

bool IsLongReal(const std::string& cell) {
  return cell.size() > 8 && cell.find_first_of(".eE") != std::string::npos &&
         ParseDouble(cell).has_value();
}

// `v` with `digits` significant digits, trailing zeros of the fraction dropped.
std::string Significant(double v, int digits) {
  std::string text = fmt::format("{:.{}g}", v, digits);
  const size_t e = text.find('e');
  std::string mantissa = text.substr(0, e), exponent = e == std::string::npos ? "" : text.substr(e);
  if (mantissa.find('.') != std::string::npos) {
    while (mantissa.back() == '0') mantissa.pop_back();
    if (mantissa.back() == '.') mantissa.pop_back();
  }
  return mantissa + exponent;
}

}  // namespace

std::vector<std::string> ShortNumbers(std::vector<std::string> cells) {
  if (std::none_of(cells.begin(), cells.end(), IsLongReal)) return cells;
  for (int digits = 4; digits <= 17; ++digits) {
    // What each cell reads as -> the value it stands for: two values must not read alike
    // ("1" for 1.0000004 beside a "1.0").
    std::map<double, double> read_as;
    bool distinct = true;
    std::vector<std::string> out = cells;
    for (std::string& cell : out) {
      const std::optional<double> v = ParseDouble(cell);
      if (!v) continue;
      if (IsLongReal(cell)) cell = Significant(*v, digits);
      const auto [it, fresh] = read_as.try_emplace(*ParseDouble(cell), *v);
      if (!fresh && it->second != *v) distinct = false;
    }
    if (distinct) return out;
  }
  return cells;
}

namespace {

// The decimals that give `value` at least `digits` significant digits, and at least one.
int DecimalsFor(double value, int digits) {
  if (value == 0 || !std::isfinite(value)) return 1;
  const int magnitude = static_cast<int>(std::floor(std::log10(std::fabs(value)))) + 1;
  return std::clamp(digits - magnitude, 1, 20);
}

std::string WithDecimals(double value, int decimals) {
  std::string text = fmt::format("{:.{}f}", value, decimals);
  // -0.0 reads as 0.0: a score rounded to zero has no sign to show.
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

}  // namespace

std::vector<std::string> FormatScores(const std::vector<double>& values) {
  std::vector<int> decimals(values.size());
  for (size_t i = 0; i < values.size(); ++i) decimals[i] = DecimalsFor(values[i], 4);
  // More digits for the values that read as another one does, until none do (17 significant
  // digits tell any two doubles apart).
  for (int round = 0; round < 20; ++round) {
    std::map<std::string, std::vector<size_t>> by_text;
    for (size_t i = 0; i < values.size(); ++i) {
      if (std::isfinite(values[i])) by_text[WithDecimals(values[i], decimals[i])].push_back(i);
    }
    bool changed = false;
    for (const auto& entry : by_text) {
      const std::vector<size_t>& at = entry.second;
      const bool differ =
          std::any_of(at.begin(), at.end(), [&](size_t i) { return values[i] != values[at[0]]; });
      if (!differ) continue;
      for (const size_t i : at) {
        if (decimals[i] < DecimalsFor(values[i], 17)) {
          ++decimals[i];
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  std::vector<std::string> out;
  out.reserve(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    out.push_back(std::isnan(values[i]) ? std::string() : WithDecimals(values[i], decimals[i]));
  }
  return out;
}

std::string FormatScore(double value) { return FormatScores({value}).front(); }

std::string FormatDouble17(double value) { return fmt::format("{:.17g}", value); }

std::string FormatRate(double per_second) {
  if (per_second >= 1e6) return fmt::format("{:.2f}M", per_second / 1e6);
  if (per_second >= 1e3) return fmt::format("{:.1f}k", per_second / 1e3);
  return fmt::format("{:.0f}", per_second);
}

namespace {

// Optimal string alignment distance: insertions, deletions, substitutions and swaps of two
// neighbours, each one edit.
size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

std::optional<std::string> Nearest(std::string_view word, const std::vector<std::string>& choices) {
  if (word.size() > 256) return std::nullopt;  // a name, not a document
  std::optional<std::string> best;
  size_t best_distance = 3;
  bool tie = false;
  for (const std::string& c : choices) {
    if (c.size() > 256) continue;
    const size_t d = EditDistance(word, c);
    if (d < best_distance) {
      best = c;
      best_distance = d;
      tie = false;
    } else if (d == best_distance) {
      tie = true;
    }
  }
  return tie ? std::nullopt : best;
}

std::string Plural(int64_t n, std::string_view word) {
  return fmt::format("{} {}{}", n, word, n == 1 ? "" : "s");
}

namespace {

// The length of the UTF-8 character at `text[i]` (RFC 3629: no overlong forms, no surrogates,
// nothing past U+10FFFF; NUL counts as none), or 0 when the bytes there are not one.
size_t Utf8CharAt(std::string_view text, size_t i) {
  const auto c = static_cast<unsigned char>(text[i]);
  const size_t n = c < 0x80           ? 1
                   : (c >> 5) == 0x6  ? 2
                   : (c >> 4) == 0xE  ? 3
                   : (c >> 3) == 0x1E ? 4
                                      : 0;
  bool ok = n > 0 && c != 0 && i + n <= text.size() && !(n == 2 && c < 0xC2);
  for (size_t k = 1; ok && k < n; ++k) {
    ok = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
  }
  if (ok && n >= 3) {
    const auto c1 = static_cast<unsigned char>(text[i + 1]);
    ok = !(c == 0xE0 && c1 < 0xA0) && !(c == 0xED && c1 >= 0xA0) &&  // overlong, surrogate
         !(c == 0xF0 && c1 < 0x90) && !(c > 0xF4 || (c == 0xF4 && c1 >= 0x90));
  }
  return ok ? n : 0;
}

bool IsContinuationByte(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }

}  // namespace

std::optional<size_t> FirstNonUtf8(std::string_view text) {
  for (size_t i = 0; i < text.size();) {
    const size_t n = Utf8CharAt(text, i);
    if (n == 0) return i;
    i += n;
  }
  return std::nullopt;
}

std::string ValidUtf8(std::string_view text) {
  std::string out(text);
  for (size_t i = 0; i < out.size();) {
    const size_t n = Utf8CharAt(out, i);
    if (n == 0) out[i++] = '?';
    i += n;
  }
  return out;
}

std::string Utf8Head(std::string_view text, size_t max_bytes) {
  if (text.size() <= max_bytes) return ValidUtf8(text);
  size_t cut = max_bytes;
  // A character is at most 4 bytes: back off at most 3 to its first.
  for (int k = 0; k < 3 && cut > 0 && IsContinuationByte(text[cut]); ++k) --cut;
  return ValidUtf8(text.substr(0, cut));
}

std::string Utf8Tail(std::string_view text, size_t max_bytes) {
  if (text.size() <= max_bytes) return ValidUtf8(text);
  size_t from = text.size() - max_bytes;
  for (int k = 0; k < 3 && from < text.size() && IsContinuationByte(text[from]); ++k) ++from;
  return ValidUtf8(text.substr(from));
}

std::optional<double> ParseDouble(std::string_view text) {
  text = Trim(text);
  if (text.empty()) return std::nullopt;
  // strtod needs a terminated string; it also accepts "inf"/"nan", which we reject.
  const std::string copy(text);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size() || errno == ERANGE || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<int64_t> ParseInt(std::string_view text) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  int64_t value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

std::vector<std::string> Split(std::string_view text, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = text.find(sep, start);
    if (pos == std::string_view::npos) {
      out.emplace_back(text.substr(start));
      return out;
    }
    out.emplace_back(text.substr(start, pos - start));
    start = pos + 1;
  }
}

std::string_view Trim(std::string_view text) {
  const char* ws = " \t\r\n";
  const size_t first = text.find_first_not_of(ws);
  if (first == std::string_view::npos) return {};
  const size_t last = text.find_last_not_of(ws);
  return text.substr(first, last - first + 1);
}

}  // namespace mcsweep
