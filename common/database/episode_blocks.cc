#include "common/database/episode_blocks.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

namespace mcsweep {
namespace {

// `v` as a JSON number that SQLite reads back as a REAL (a point or an exponent in it, so
// -200 is "-200.0") and to the bit (shortest round-trip digits).
void AppendReal(std::string* out, double v) {
  char buf[40];
  char* end = buf;
  if (v == std::trunc(v) && std::fabs(v) < 1e15) {  // the common case: whole numbers of reward
    if (v == 0 && std::signbit(v)) *end++ = '-';
    end = std::to_chars(end, buf + sizeof buf, static_cast<int64_t>(v)).ptr;
    *end++ = '.';
    *end++ = '0';
  } else {
    end = fmt::format_to(buf, "{}", v);  // shortest round-trip digits (Dragonbox)
    if (std::memchr(buf, '.', static_cast<size_t>(end - buf)) == nullptr &&
        std::memchr(buf, 'e', static_cast<size_t>(end - buf)) == nullptr) {
      *end++ = '.';
      *end++ = '0';
    }
  }
  out->append(buf, end);
}

void AppendInt(std::string* out, int64_t v) {
  char buf[24];
  out->append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// The JSON array of `n` fields got by `field(row)`: NaN as null when `nulls`. False when a value
// is not finite otherwise.
template <typename Field>
bool AppendReals(std::string* out, const EpisodeResult* rows, size_t n, bool nulls, Field field) {
  out->clear();
  out->push_back('[');
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) out->push_back(',');
    const double v = field(rows[i]);
    if (std::isnan(v) && nulls) {
      out->append("null");
    } else if (!std::isfinite(v)) {
      return false;
    } else {
      AppendReal(out, v);
    }
  }
  out->push_back(']');
  return true;
}

// The column of a field NaN where absent: nullopt when no episode has it.
template <typename Field>
bool OptionalReals(std::optional<std::string>* out, const EpisodeResult* rows, size_t n,
                   Field field) {
  bool any = false;
  for (size_t i = 0; i < n && !any; ++i) any = !std::isnan(field(rows[i]));
  if (!any) {
    out->reset();
    return true;
  }
  if (!out->has_value()) out->emplace();
  return AppendReals(&**out, rows, n, true, field);
}

Status EncodeMetrics(const EpisodeResult* rows, size_t n, std::optional<std::string>* out) {
  std::vector<std::string_view> names;  // first appearance order; a program's few
  for (size_t i = 0; i < n; ++i) {
    for (const auto& [name, value] : rows[i].metrics) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  if (names.empty()) {
    out->reset();
    return Status::Ok();
  }
  std::string& text = out->emplace();
  text.push_back('{');
  for (size_t k = 0; k < names.size(); ++k) {
    for (const char c : names[k]) {
      if (c == '"' || c == '\\' || static_cast<unsigned char>(c) < 0x20) {
        return Status::InvalidArgument(fmt::format("metric name '{}' needs escaping", names[k]));
      }
    }
    if (k > 0) text.push_back(',');
    text.push_back('"');
    text.append(names[k]);
    text.append("\":[");
    for (size_t i = 0; i < n; ++i) {
      if (i > 0) text.push_back(',');
      const auto& m = rows[i].metrics;
      const auto it =
          std::find_if(m.begin(), m.end(), [&](const auto& p) { return p.first == names[k]; });
      if (it == m.end()) {
        text.append("null");
      } else if (!std::isfinite(it->second)) {
        return Status::InvalidArgument(fmt::format("metric {} not finite", names[k]));
      } else {
        AppendReal(&text, it->second);
      }
    }
    text.push_back(']');
  }
  text.push_back('}');
  return Status::Ok();
}

// Reads JSON arrays of numbers and nulls as EncodeEpisodeBlock writes them.
class ArrayReader {
 public:
  explicit ArrayReader(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}
  bool Open() { return Take('['); }
  // The next value (NaN for null); false at the array's end or on text not ours.
  bool Next(double* v, bool* done) {
    if (p_ < end_ && *p_ == ']') {
      ++p_;
      *done = true;
      return true;
    }
    if (count_ > 0 && !Take(',')) return false;
    ++count_;
    *done = false;
    if (end_ - p_ >= 4 && std::memcmp(p_, "null", 4) == 0) {
      p_ += 4;
      *v = std::nan("");
      return true;
    }
    const auto r = std::from_chars(p_, end_, *v);
    if (r.ec != std::errc()) return false;
    p_ = r.ptr;
    return true;
  }
  bool Take(char c) {
    if (p_ == end_ || *p_ != c) return false;
    ++p_;
    return true;
  }
  // The text up to the next `c`, which is skipped.
  bool Until(char c, std::string_view* out) {
    const char* at = static_cast<const char*>(std::memchr(p_, c, static_cast<size_t>(end_ - p_)));
    if (at == nullptr) return false;
    *out = std::string_view(p_, static_cast<size_t>(at - p_));
    p_ = at + 1;
    return true;
  }
  bool AtEnd() const { return p_ == end_; }
  void Restart() { count_ = 0; }

 private:
  const char* p_;
  const char* end_;
  int64_t count_ = 0;
};

// Reads the array `text` into field `set` of the block's `n` episodes from `out[0]`.
template <typename Set>
bool ReadArray(std::string_view text, EpisodeResult* out, int64_t n, Set set) {
  ArrayReader r(text);
  if (!r.Open()) return false;
  for (int64_t i = 0;; ++i) {
    double v = 0;
    bool done = false;
    if (!r.Next(&v, &done)) return false;
    if (done) return i == n && r.AtEnd();
    if (i == n) return false;
    set(out[i], v);
  }
}

bool ReadMetrics(std::string_view text, EpisodeResult* out, int64_t n) {
  ArrayReader r(text);
  if (!r.Take('{')) return false;
  if (r.Take('}')) return r.AtEnd();
  for (bool first = true;; first = false) {
    if (!first && !r.Take(',')) return r.Take('}') && r.AtEnd();
    std::string_view name;
    if (!r.Take('"') || !r.Until('"', &name) || !r.Take(':') || !r.Open()) return false;
    r.Restart();
    for (int64_t i = 0;; ++i) {
      double v = 0;
      bool done = false;
      if (!r.Next(&v, &done)) return false;
      if (done) {
        if (i != n) return false;
        break;
      }
      if (i == n) return false;
      if (!std::isnan(v)) out[i].metrics.emplace_back(std::string(name), v);
    }
    r.Restart();
  }
}

}  // namespace

Status EncodeEpisodeBlock(const EpisodeResult* rows, size_t n, EpisodeBlockText* out) {
  if (n == 0 || n > static_cast<size_t>(kMaxBlockEpisodes)) {
    return Status::InvalidArgument(fmt::format("a block of {} episodes", n));
  }
  const auto bad = [&rows](const char* what) {
    return Status::InvalidArgument(fmt::format("episode {}: {}", rows[0].episode, what));
  };
  if (!AppendReals(&out->total_reward, rows, n, false,
                   [](const EpisodeResult& r) { return r.total_reward; })) {
    return bad("a total reward not finite");
  }
  if (!AppendReals(&out->seconds, rows, n, false,
                   [](const EpisodeResult& r) { return r.seconds; })) {
    return bad("a time not finite");
  }
  if (!OptionalReals(&out->epsilon, rows, n, [](const EpisodeResult& r) { return r.epsilon; })) {
    return bad("an epsilon not finite");
  }
  if (!OptionalReals(&out->eval_reward, rows, n,
                     [](const EpisodeResult& r) { return r.eval_reward; })) {
    return bad("an evaluation reward not finite");
  }
  out->steps.assign(1, '[');
  out->reached_goal.assign(1, '[');
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) {
      out->steps.push_back(',');
      out->reached_goal.push_back(',');
    }
    AppendInt(&out->steps, rows[i].steps);
    out->reached_goal.push_back(rows[i].reached_goal ? '1' : '0');
  }
  out->steps.push_back(']');
  out->reached_goal.push_back(']');
  return EncodeMetrics(rows, n, &out->metrics);
}

void BindEpisodeBlock(sqlite3_stmt* s, int first, const EpisodeBlockText& t) {
  const auto text = [s](int i, const std::string& v) {
    sqlite3_bind_text(s, i, v.data(), static_cast<int>(v.size()), SQLITE_STATIC);
  };
  const auto nullable = [s, &text](int i, const std::optional<std::string>& v) {
    if (v) {
      text(i, *v);
    } else {
      sqlite3_bind_null(s, i);
    }
  };
  text(first, t.total_reward);
  text(first + 1, t.steps);
  text(first + 2, t.reached_goal);
  nullable(first + 3, t.epsilon);
  text(first + 4, t.seconds);
  nullable(first + 5, t.eval_reward);
  nullable(first + 6, t.metrics);
}

Status DecodeEpisodeBlock(const EpisodeBlockView& b, std::vector<EpisodeResult>* out) {
  if (b.episodes < 1 || b.episodes > kMaxBlockEpisodes) {
    return Status::InvalidArgument(
        fmt::format("a stored block of {} episodes at episode {}", b.episodes, b.first_episode));
  }
  const size_t at = out->size();
  out->resize(at + static_cast<size_t>(b.episodes));
  EpisodeResult* rows = out->data() + at;
  for (int64_t i = 0; i < b.episodes; ++i) rows[i].episode = b.first_episode + i;
  const int64_t n = b.episodes;
  bool ok =
      ReadArray(b.total_reward, rows, n, [](EpisodeResult& r, double v) { r.total_reward = v; }) &&
      ReadArray(b.steps, rows, n,
                [](EpisodeResult& r, double v) { r.steps = static_cast<int64_t>(v); }) &&
      ReadArray(b.reached_goal, rows, n,
                [](EpisodeResult& r, double v) { r.reached_goal = v != 0; }) &&
      ReadArray(b.seconds, rows, n, [](EpisodeResult& r, double v) { r.seconds = v; });
  if (ok && b.epsilon) {
    ok = ReadArray(*b.epsilon, rows, n, [](EpisodeResult& r, double v) { r.epsilon = v; });
  }
  if (ok && b.eval_reward) {
    ok = ReadArray(*b.eval_reward, rows, n, [](EpisodeResult& r, double v) { r.eval_reward = v; });
  }
  if (ok && b.metrics) ok = ReadMetrics(*b.metrics, rows, n);
  if (!ok) {
    out->resize(at);
    return Status::InvalidArgument(
        fmt::format("the stored block at episode {} is not as mcsweep writes it", b.first_episode));
  }
  return Status::Ok();
}

}  // namespace mcsweep
