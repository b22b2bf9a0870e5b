// The store's WAL checkpoints, run from a thread of their own: the coordinator's loop only
// appends to the WAL, and never waits for a checkpoint's copy into the database file or its
// fsync (which, run by the committing thread as SQLite does by default, took most of a busy
// loop's time between commits: 1.7-1.8M episodes/s against 2.5-2.7M without them).
#ifndef MCSWEEP_COORDINATOR_WAL_CHECKPOINTER_H_
#define MCSWEEP_COORDINATOR_WAL_CHECKPOINTER_H_

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/status.h"

struct sqlite3;

namespace mcsweep {

class WalCheckpointer {
 public:
  // Opens a connection of its own to the WAL-mode database at `path` and checkpoints it
  // (PASSIVE: never blocking the writer or a reader) every `period_ms`, whenever frames are
  // there to copy.
  static StatusOr<std::unique_ptr<WalCheckpointer>> Start(const std::string& path,
                                                          int period_ms = 50);
  // Stops the thread and closes its connection (the last connection to close checkpoints what
  // is left, as SQLite does).
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  // Checkpoints done so far of a WAL that had frames (for tests).
  int64_t checkpoints() const;

 private:
  WalCheckpointer(sqlite3* db, int period_ms);
  void Loop();

  sqlite3* db_;
  const int period_ms_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  int64_t checkpoints_ = 0;
  std::thread thread_;
};

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_WAL_CHECKPOINTER_H_
