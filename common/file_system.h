// The files the code reads and writes itself, through one small interface (as LevelDB's Env):
// the real disk by default, and in a test one that fails on demand, so that what a full or
// failing disk does to a job is tested, not assumed.
#ifndef MCSWEEP_COMMON_FILE_SYSTEM_H_
#define MCSWEEP_COMMON_FILE_SYSTEM_H_

#include <cstddef>
#include <string>
#include <string_view>

#include "common/status.h"

namespace mcsweep {

class FileSystem {
 public:
  virtual ~FileSystem() = default;
  // The whole file. InvalidArgument when it is longer than `max_bytes` (nothing more is read);
  // IoError naming it and the system's reason when it cannot be opened or read.
  [[nodiscard]] virtual StatusOr<std::string> ReadFile(const std::string& path,
                                                       size_t max_bytes) = 0;
  // `bytes` as the file's whole content: created (mode 0600 before the umask) or truncated, every
  // byte written. IoError naming it and the system's reason otherwise.
  [[nodiscard]] virtual Status WriteFile(const std::string& path, std::string_view bytes) = 0;
};

// The disk, through POSIX calls (retried on EINTR; short writes continued). Safe from any thread.
FileSystem& RealFileSystem();

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_FILE_SYSTEM_H_
