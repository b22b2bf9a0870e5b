#include "client/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace mcsweep {
namespace {

std::string Eta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 90) return fmt::format("{:.0f} s", seconds);
  if (seconds < 5400) return fmt::format("{:.0f} min", seconds / 60);
  return fmt::format("{:.1f} h", seconds / 3600);
}

}  // namespace

std::string ProgressLine(const SweepCounts& c, double rate) {
  const int64_t jobs =
      c.queued + c.running + c.paused + c.done + c.stopped + c.failed + c.cancelled + c.to_propose;
  const double left = static_cast<double>(c.episodes_total - c.episodes_stored);
  // A scheduler's counts only where there is one: most sweeps run every job to the end.
  std::string scheduled;
  if (c.paused > 0 || c.stopped > 0) {
    scheduled = fmt::format(", {} paused, {} stopped early", c.paused, c.stopped);
  }
  return fmt::format(
      "{}/{} jobs done, {} running{}, {} failed, {}/{} episodes, {:.0f} episodes/s, ETA {}", c.done,
      jobs, c.running, scheduled, c.failed, c.episodes_stored, c.episodes_total, rate,
      Eta(rate > 0 ? left / rate : NAN));
}

bool Finished(const SweepCounts& c) {
  return c.queued == 0 && c.running == 0 && c.paused == 0 && c.to_propose == 0;
}

ProgressBar::ProgressBar(int64_t total, std::string unit)
    : total_(total > 0 ? total : 1), unit_(std::move(unit)), enabled_(isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::SetTotal(int64_t total) { total_ = total > 0 ? total : 1; }

void ProgressBar::Update(int64_t done, const std::string& detail) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(kWidth * done / total_);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.append(static_cast<size_t>(kWidth - filled), '.');
  std::fprintf(stderr, "\r[%s] %lld/%lld %s %s\x1b[K", bar.c_str(), static_cast<long long>(done),
               static_cast<long long>(total_), unit_.c_str(), detail.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!enabled_ || !drawn_) return;
  std::fprintf(stderr, "\r\x1b[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace mcsweep
