// ProgressBar: a one-line bar redrawn on a terminal's stderr, at most ten times a second.
//
// It draws only when stderr is a terminal, so pipes, files and CI logs stay clean. Not thread
// safe: one thread updates it.
#ifndef MCSWEEP_CLIENT_PROGRESS_H_
#define MCSWEEP_CLIENT_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <string>

#include "common/records.h"

namespace mcsweep {

class ProgressBar {
 public:
  // `total` units make the bar full; `unit` names them ("episodes").
  ProgressBar(int64_t total, std::string unit);
  ~ProgressBar();

  // Redraws with `done` units finished and `detail` after the count, if a tenth of a second has
  // passed since the last draw (or `done` == total).
  void Update(int64_t done, const std::string& detail);
  // The total changed (a scheduler stopped jobs: their episodes will not run).
  void SetTotal(int64_t total);
  // Clears the line.
  void Finish();

  bool enabled() const { return enabled_; }

 private:
  int64_t total_;
  std::string unit_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_;
};

// "12/15 jobs done, 2 running, 0 failed, 51234/75000 episodes, 2345 episodes/s, ETA 10 s"
std::string ProgressLine(const SweepCounts& c, double episodes_per_second);
// Nothing queued and nothing running.
bool Finished(const SweepCounts& c);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_PROGRESS_H_
