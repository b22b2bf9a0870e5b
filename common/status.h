// Status and StatusOr<T>: errors as values at module boundaries.
//
// A Status is either OK or carries a code and a human-readable message that names what was wrong
// (the file, line, key and what was expected, where those apply). Code that talks to a library
// (ZeroMQ, SQLite, yaml-cpp) translates that library's errors into a Status in one place.
// Status and StatusOr are plain values: copy them, return them, inspect them from any thread.
#ifndef MCSWEEP_COMMON_STATUS_H_
#define MCSWEEP_COMMON_STATUS_H_

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

namespace mcsweep {

class [[nodiscard]] Status {
 public:
  enum class Code {
    kOk = 0,
    kInvalidArgument,  // bad user input: exit code 2
    kNotFound,
    kIoError,
    kUnavailable,  // a peer did not answer in time
    kInternal,
  };

  Status() = default;

  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string msg) {
    return Status(Code::kInvalidArgument, std::move(msg));
  }
  static Status NotFound(std::string msg) { return Status(Code::kNotFound, std::move(msg)); }
  static Status IoError(std::string msg) { return Status(Code::kIoError, std::move(msg)); }
  static Status Unavailable(std::string msg) { return Status(Code::kUnavailable, std::move(msg)); }
  static Status Internal(std::string msg) { return Status(Code::kInternal, std::move(msg)); }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }

  // The process exit code this status maps to: 0 ok, 2 bad input (including naming something
  // that does not exist), 1 anything else.
  int ExitCode() const {
    if (ok()) return 0;
    return code_ == Code::kInvalidArgument || code_ == Code::kNotFound ? 2 : 1;
  }

  // A copy whose message is prefixed with `context` and ": ".
  Status WithContext(const std::string& context) const {
    if (ok()) return *this;
    return Status(code_, context + ": " + message_);
  }

 private:
  Status(Code code, std::string msg) : code_(code), message_(std::move(msg)) {}

  Code code_ = Code::kOk;
  std::string message_;
};

// Holds either a value or a non-OK Status.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    if (status_.ok()) Die("StatusOr built from an OK status without a value");
  }
  StatusOr(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }

  // Precondition: ok(); on an error these abort the process with the status's message, in
  // every build (a bug, not an input error). On a temporary StatusOr they return the value
  // itself, not a reference into the temporary, so `for (auto& x : *Load())` is safe.
  T& value() & { return Checked(); }
  const T& value() const& { return Checked(); }
  T value() && { return std::move(Checked()); }
  T* operator->() { return &Checked(); }
  const T* operator->() const { return &Checked(); }
  T& operator*() & { return Checked(); }
  const T& operator*() const& { return Checked(); }
  T operator*() && { return std::move(Checked()); }

 private:
  [[noreturn]] static void Die(const std::string& why) {
    std::fprintf(stderr, "mcsweep: fatal: %s\n", why.c_str());
    std::abort();
  }
  T& Checked() {
    if (!value_) Die("value of a StatusOr holding an error: " + status_.message());
    return *value_;
  }
  const T& Checked() const {
    if (!value_) Die("value of a StatusOr holding an error: " + status_.message());
    return *value_;
  }

  Status status_;
  std::optional<T> value_;
};

}  // namespace mcsweep

#define MCSWEEP_RETURN_IF_ERROR(expr)                  \
  do {                                                 \
    ::mcsweep::Status _mcsweep_status = (expr);        \
    if (!_mcsweep_status.ok()) return _mcsweep_status; \
  } while (0)

#endif  // MCSWEEP_COMMON_STATUS_H_
