// ChildProcess: a program the worker runs for a job (a user's trainer), held to bounds. It is
// started through /bin/sh -c (the command is the worker operator's, never a sweep file's) in a
// process group of its own and a working directory given, with stdin, stdout and stderr piped.
// The worker writes lines to its stdin and reads its stdout line by line, each read bounded in
// time (silence) and each line in size; the last bytes of stderr are kept for a failure's reason.
// Kill() ends the whole group, children of children too. One thread uses a ChildProcess; its
// destructor kills and reaps what is still running.
#ifndef MCSWEEP_WORKER_CHILD_PROCESS_H_
#define MCSWEEP_WORKER_CHILD_PROCESS_H_

#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace mcsweep {

struct ChildLimits {
  size_t max_line_bytes = 1 << 20;  // a stdout line longer than this fails the read
  size_t stderr_tail_bytes = 4096;  // what is kept of stderr
  // The most processes the program and everything it starts may be at once (a fork bomb stops
  // there), through a pids cgroup of its own (cgroup v1's pids hierarchy or v2's unified one,
  // where this process may create one); 0: no bound.
  int64_t max_processes = 0;
  // The cores it and all it starts may run on (its affinity mask; and the cgroup's cpuset where
  // one is made and has the controller); empty: no pinning.
  std::vector<int> cpu_ids;
  // The most address space each of its processes may map (RLIMIT_AS; and the cgroup's
  // memory.max where it has the controller); 0: no bound.
  int64_t memory_bytes = 0;
  // Variables set in its environment (NAME=VALUE), over the worker's own.
  std::vector<std::string> env;
};

// Whether this process can bound a child's processes (a pids cgroup it may create).
bool CanBoundProcesses();

class ChildProcess {
 public:
  // Starts `command` under /bin/sh -c in `working_dir` (which must exist). IoError when it
  // cannot be started.
  static StatusOr<std::unique_ptr<ChildProcess>> Start(const std::string& command,
                                                       const std::string& working_dir,
                                                       ChildLimits limits = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Writes `line` and a newline to its stdin. IoError when it no longer reads (it exited).
  Status WriteLine(std::string_view line);
  // Closes its stdin (the end of the control lines).
  void CloseInput();

  // The next line of its stdout, without its newline; nullopt at the end of its output (it
  // closed stdout or exited). Unavailable when no line came within `timeout_seconds`;
  // InvalidArgument for a line over the limit (the read stops there). Reads stderr meanwhile.
  StatusOr<std::optional<std::string>> ReadLine(double timeout_seconds);

  // Ends the process group (SIGKILL) and reaps the process.
  void Kill();
  // Waits up to `timeout_seconds` for it to exit (reading what it still writes to stderr) and
  // returns its exit code, or 128 + the signal that ended it; nullopt when it is still running.
  std::optional<int> Wait(double timeout_seconds);

  // The last bytes it wrote to stderr (at most ChildLimits::stderr_tail_bytes).
  const std::string& stderr_tail() const { return stderr_tail_; }
  pid_t pid() const { return pid_; }
  // Its processes now, as its cgroup counts them; -1 without one (max_processes 0, or none
  // could be made: then nothing bounds them).
  int64_t processes() const;

 private:
  ChildProcess(pid_t pid, int in, int out, int err, ChildLimits limits, std::string cage);
  // Reads what stdout and stderr hold, waiting up to `timeout_seconds` for something.
  void Pump(double timeout_seconds);
  void KeepStderr(const char* data, size_t n);
  void CloseAll();

  pid_t pid_;
  int in_, out_, err_;
  ChildLimits limits_;
  std::string buffer_;  // stdout read; what is not yet returned starts at start_
  size_t start_ = 0;
  size_t pending() const { return buffer_.size() - start_; }
  bool out_closed_ = false;
  std::string stderr_tail_;
  std::optional<int> exit_code_;
  std::string cage_;  // its pids cgroup's directory; "" without one
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_CHILD_PROCESS_H_
