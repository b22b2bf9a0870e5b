#include "common/file_system.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mcsweep {
namespace {

Status SystemError(const std::string& what, const std::string& path) {
  return Status::IoError("cannot " + what + " " + path + ": " + std::strerror(errno));
}

class PosixFileSystem : public FileSystem {
 public:
  StatusOr<std::string> ReadFile(const std::string& path, size_t max_bytes) override {
    int fd;
    do {
      fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    } while (fd < 0 && errno == EINTR);
    if (fd < 0) return SystemError("open", path);
    std::string out;
    char chunk[4096];
    for (;;) {
      const ssize_t n = read(fd, chunk, sizeof(chunk));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const Status error = SystemError("read", path);
        close(fd);
        return error;
      }
      if (n == 0) break;
      if (out.size() + static_cast<size_t>(n) > max_bytes) {
        close(fd);
        return Status::InvalidArgument(path + ": longer than " + std::to_string(max_bytes) +
                                       " bytes");
      }
      out.append(chunk, static_cast<size_t>(n));
    }
    close(fd);
    return out;
  }

  Status WriteFile(const std::string& path, std::string_view bytes) override {
    int fd;
    do {
      fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    } while (fd < 0 && errno == EINTR);
    if (fd < 0) return SystemError("open", path);
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const Status error = SystemError("write", path);
        close(fd);
        return error;
      }
      done += static_cast<size_t>(n);
    }
    if (close(fd) != 0) return SystemError("write", path);
    return Status::Ok();
  }
};

}  // namespace

FileSystem& RealFileSystem() {
  static PosixFileSystem* const kDisk = new PosixFileSystem();
  return *kDisk;
}

}  // namespace mcsweep
