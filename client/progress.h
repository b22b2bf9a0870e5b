// ProgressBar: a one-line bar redrawn in place on a terminal's stderr, at most ten times a second,
// never wider than the terminal.
//
// It draws only when stderr is a terminal, so pipes, files and CI logs stay clean. The line is
// laid out for the terminal's width at each draw (a resized window is followed): the bar shrinks
// first, then the least important fields are left out, so the line never wraps (a wrapped line
// cannot be redrawn with '\r' and fills the screen with copies). Not thread safe: one thread
// updates it.
#ifndef MCSWEEP_CLIENT_PROGRESS_H_
#define MCSWEEP_CLIENT_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "common/records.h"

namespace mcsweep {

// One field after the bar's count. When the terminal is too narrow for every field, those of
// the highest rank are left out first (the last of them first); the rest keep their order.
struct ProgressField {
  std::string text;
  int rank = 0;
};

// "[#########.........] 45% 51234/75000 episodes | 12/15 jobs done, 2 running, ETA 10 s", at
// most `width` - 1 characters (a line that fills the last column wraps on some terminals).
std::string LayoutProgress(int width, int64_t done, int64_t total, const std::string& unit,
                           const std::vector<ProgressField>& fields);

// The columns of the terminal on `fd`; else $COLUMNS; else 80.
int TerminalWidth(int fd);

class ProgressBar {
 public:
  // `total` units make the bar full; `unit` names them ("episodes").
  ProgressBar(int64_t total, std::string unit);
  ~ProgressBar();

  // Redraws with `done` units finished and `fields` after the count, if a tenth of a second has
  // passed since the last draw (or `done` == total).
  void Update(int64_t done, const std::vector<ProgressField>& fields);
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

// A sweep's fields for the bar (its episodes are the bar's own count): jobs done, running,
// paused and stopped (with a scheduler), failed (when some did), the rate, and the ETA while
// anything is left to run (not after a cancel).
std::vector<ProgressField> SweepProgressFields(const SweepCounts& c, double episodes_per_second);
// The same as one line of text, with the episodes:
// "12/15 jobs done, 2 running, 0 failed, 51234/75000 episodes, 2345 episodes/s, ETA 10 s"
std::string ProgressLine(const SweepCounts& c, double episodes_per_second);
// Nothing queued and nothing running.
bool Finished(const SweepCounts& c);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_PROGRESS_H_
