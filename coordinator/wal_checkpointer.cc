#include "coordinator/wal_checkpointer.h"

#include <sqlite3.h>

#include <chrono>

namespace mcsweep {

StatusOr<std::unique_ptr<WalCheckpointer>> WalCheckpointer::Start(const std::string& path,
                                                                  int period_ms) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return Status::IoError("cannot open '" + path + "' to checkpoint it: " + msg);
  }
  return std::unique_ptr<WalCheckpointer>(new WalCheckpointer(db, period_ms));
}

WalCheckpointer::WalCheckpointer(sqlite3* db, int period_ms)
    : db_(db), period_ms_(period_ms), thread_([this] { Loop(); }) {}

WalCheckpointer::~WalCheckpointer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  sqlite3_close(db_);
}

int64_t WalCheckpointer::checkpoints() const {
  std::lock_guard<std::mutex> lock(mu_);
  return checkpoints_;
}

void WalCheckpointer::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!wake_.wait_for(lock, std::chrono::milliseconds(period_ms_), [this] { return stop_; })) {
    lock.unlock();
    int frames = 0, copied = 0;  // the WAL's frames, and how many are in the file now
    // PASSIVE copies what no reader still needs, and takes no lock a writer waits for. A busy or
    // failed one is tried again next period; the WAL keeps every commit meanwhile.
    int rc = sqlite3_wal_checkpoint_v2(db_, "main", SQLITE_CHECKPOINT_PASSIVE, &frames, &copied);
    if (rc == SQLITE_OK && frames < 0) {
      // A connection learns the file is in WAL mode when it first reads it.
      sqlite3_exec(db_, "SELECT COUNT(*) FROM sqlite_master", nullptr, nullptr, nullptr);
      rc = sqlite3_wal_checkpoint_v2(db_, "main", SQLITE_CHECKPOINT_PASSIVE, &frames, &copied);
    }
    lock.lock();
    if (rc == SQLITE_OK && frames > 0) ++checkpoints_;
  }
}

}  // namespace mcsweep
