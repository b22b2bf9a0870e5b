#include "client/progress.h"

#include <fmt/format.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/text.h"

namespace mcsweep {
namespace {

constexpr int kBarWidth = 30;
constexpr int kNarrowestBar = 10;

std::string Eta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 90) return fmt::format("{:.0f} s", seconds);
  if (seconds < 5400) return fmt::format("{:.0f} min", seconds / 60);
  return fmt::format("{:.1f} h", seconds / 3600);
}

std::string Compose(int bar_width, bool with_unit, int64_t done, int64_t total,
                    const std::string& unit, const std::vector<const ProgressField*>& fields) {
  std::string line;
  if (bar_width > 0) {
    const int64_t filled = std::clamp<int64_t>(bar_width * done / total, 0, bar_width);
    line = "[" + std::string(static_cast<size_t>(filled), '#') +
           std::string(static_cast<size_t>(bar_width - filled), '.') + "] ";
    line += fmt::format("{}% ", std::clamp<int64_t>(100 * done / total, 0, 100));
  }
  line += fmt::format("{}/{}", done, total);
  if (with_unit) line += " " + unit;
  for (size_t i = 0; i < fields.size(); ++i) {
    line += (i == 0 ? " | " : ", ") + fields[i]->text;
  }
  return line;
}

}  // namespace

std::string LayoutProgress(int width, int64_t done, int64_t total, const std::string& unit,
                           const std::vector<ProgressField>& fields) {
  const size_t room = static_cast<size_t>(std::max(width - 1, 1));
  total = std::max<int64_t>(total, 1);
  // The bar's width follows the terminal's alone, so it does not jump between redraws.
  const int bar = std::clamp(width / 4, kNarrowestBar, kBarWidth);
  std::vector<const ProgressField*> kept;
  for (const ProgressField& f : fields) kept.push_back(&f);
  while (true) {
    const std::string line = Compose(bar, true, done, total, unit, kept);
    if (line.size() <= room) return line;
    if (kept.empty()) break;
    // The last field of the highest rank goes.
    auto drop = kept.begin();
    for (auto it = kept.begin(); it != kept.end(); ++it) {
      if ((*it)->rank >= (*drop)->rank) drop = it;
    }
    kept.erase(drop);
  }
  // Too narrow for a bar and the count: the count, then as much of it as fits.
  for (const bool with_unit : {true, false}) {
    const std::string bare = Compose(0, with_unit, done, total, unit, {});
    if (bare.size() <= room) return bare;
  }
  return Compose(0, false, done, total, unit, {}).substr(0, room);
}

int TerminalWidth(int fd) {
  winsize size{};
  if (ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
  if (const char* columns = std::getenv("COLUMNS")) {
    const long n = std::strtol(columns, nullptr, 10);
    if (n > 0 && n <= 10000) return static_cast<int>(n);
  }
  return 80;
}

namespace {

// The sweep's fields; with `episodes`, its episode count before the rate (for a line of text,
// which has no bar to show it).
std::vector<ProgressField> SweepFields(const SweepCounts& c, double rate, bool episodes) {
  const int64_t jobs =
      c.queued + c.running + c.paused + c.done + c.stopped + c.failed + c.cancelled + c.to_propose;
  std::vector<ProgressField> fields;
  fields.push_back({fmt::format("{}/{} jobs done", c.done, jobs), 1});
  fields.push_back({fmt::format("{} running", c.running), 3});
  // A scheduler's counts only where there is one: most sweeps run every job to the end.
  if (c.paused > 0 || c.stopped > 0) {
    fields.push_back({fmt::format("{} paused", c.paused), 3});
    fields.push_back({fmt::format("{} stopped early", c.stopped), 2});
  }
  if (c.cancelled > 0) fields.push_back({fmt::format("{} cancelled", c.cancelled), 2});
  fields.push_back({fmt::format("{} failed", c.failed), c.failed > 0 ? 1 : 4});
  if (episodes) {
    fields.push_back({fmt::format("{}/{} episodes", c.episodes_stored, c.episodes_total), 0});
  }
  fields.push_back({fmt::format("{} episodes/s", FormatRate(rate)), 2});
  // Only while something is left to run: a finished sweep has no ETA, and a cancelled one's
  // running jobs are stopping, not running to their end.
  if (!Finished(c) && c.cancelled > 0 && c.queued == 0 && c.paused == 0) {
    fields.push_back({"stopping", 0});
  } else if (!Finished(c)) {
    // From environment steps (common/eta.h), not episodes: an episode's cost falls by orders of
    // magnitude as its agent learns. Unknown until every job is seen or a whole one has run.
    fields.push_back({"ETA " + (c.eta_seconds >= 0 ? Eta(c.eta_seconds) : "unknown"), 0});
  }
  return fields;
}

}  // namespace

std::vector<ProgressField> SweepProgressFields(const SweepCounts& c, double rate) {
  return SweepFields(c, rate, false);
}

std::string ProgressLine(const SweepCounts& c, double rate) {
  std::string line;
  for (const ProgressField& f : SweepFields(c, rate, true)) {
    line += (line.empty() ? "" : ", ") + f.text;
  }
  return line;
}

bool Finished(const SweepCounts& c) {
  return c.queued == 0 && c.running == 0 && c.paused == 0 && c.to_propose == 0;
}

ProgressBar::ProgressBar(int64_t total, std::string unit)
    : total_(total > 0 ? total : 1), unit_(std::move(unit)), enabled_(isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::SetTotal(int64_t total) { total_ = total > 0 ? total : 1; }

void ProgressBar::Update(int64_t done, const std::vector<ProgressField>& fields) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  const std::string line =
      LayoutProgress(TerminalWidth(STDERR_FILENO), done, total_, unit_, fields);
  // Back to the line's start, the line, then clear what a longer line left to its right.
  std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!enabled_ || !drawn_) return;
  std::fprintf(stderr, "\r\x1b[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace mcsweep
