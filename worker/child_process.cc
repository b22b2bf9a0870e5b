#include "worker/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <ctime>

#include "common/file_system.h"
#include "common/resources.h"
#include "common/steady_seconds.h"

namespace mcsweep {
namespace {

void CloseFd(int* fd) {
  if (*fd >= 0) close(*fd);
  *fd = -1;
}

int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 255;
}

// A cgroup control file's text; "" when it cannot be read.
std::string CgroupText(const std::string& path) {
  auto text = RealFileSystem().ReadFile(path, 1 << 20);
  return text.ok() ? *std::move(text) : std::string();
}

bool WriteCgroup(const std::string& path, const std::string& text) {
  return RealFileSystem().WriteFile(path, text).ok();
}

// Where this process may make pids cgroups: cgroup v1's pids hierarchy or v2's unified root,
// found by making one and seeing that it has pids.max; "" where neither works.
const std::string& PidsRoot() {
  static const std::string root = [] {
    for (const std::string dir : {"/sys/fs/cgroup/pids", "/sys/fs/cgroup"}) {
      const std::string probe = dir + "/mcsweep-probe-" + std::to_string(getpid());
      if (mkdir(probe.c_str(), 0755) != 0) continue;
      const bool bounded = access((probe + "/pids.max").c_str(), W_OK) == 0;
      rmdir(probe.c_str());
      if (bounded) return dir;
    }
    return std::string();
  }();
  return root;
}

// A new pids cgroup holding at most `max` processes; "" when none can be made.
std::string MakeCage(int64_t max) {
  static std::atomic<int64_t> next{0};
  if (PidsRoot().empty()) return "";
  const std::string dir =
      PidsRoot() + "/mcsweep-" + std::to_string(getpid()) + "-" + std::to_string(next.fetch_add(1));
  if (mkdir(dir.c_str(), 0755) != 0) return "";
  if (!WriteCgroup(dir + "/pids.max", std::to_string(max))) {
    rmdir(dir.c_str());
    return "";
  }
  return dir;
}

// Kills every process in the cgroup until none is left (a fork bomb's last forks included),
// then removes it: bounded, 2 s at most.
void EmptyCage(const std::string& dir) {
  for (int round = 0; round < 400; ++round) {
    const std::string procs = CgroupText(dir + "/cgroup.procs");
    bool any = false;
    size_t at = 0;
    while (at < procs.size()) {
      const size_t end = procs.find('\n', at);
      const std::string line = procs.substr(at, end == std::string::npos ? end : end - at);
      at = end == std::string::npos ? procs.size() : end + 1;
      if (line.empty()) continue;
      any = true;
      kill(static_cast<pid_t>(std::stol(line)), SIGKILL);
    }
    if (!any && rmdir(dir.c_str()) == 0) return;
    const timespec pause{0, 5 * 1000 * 1000};
    nanosleep(&pause, nullptr);
  }
}

}  // namespace

bool CanBoundProcesses() { return !PidsRoot().empty(); }

namespace {

// What the child sets up before it runs anything, made before the fork (after it, only async-
// signal-safe calls are made): its cores, its address-space bound, its environment (the
// worker's, with `limits.env` set over it).
struct ExecSetup {
  explicit ExecSetup(const ChildLimits& limits) {
    CPU_ZERO(&cores);
    for (const int c : limits.cpu_ids) {
      if (c >= 0 && c < CPU_SETSIZE) CPU_SET(c, &cores);
    }
    memory = {static_cast<rlim_t>(limits.memory_bytes), static_cast<rlim_t>(limits.memory_bytes)};
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string_view v(*e);
      const std::string_view name = v.substr(0, v.find('='));
      const bool replaced =
          std::any_of(limits.env.begin(), limits.env.end(), [&](const std::string& s) {
            return s.size() > name.size() && s.compare(0, name.size(), name) == 0 &&
                   s[name.size()] == '=';
          });
      if (!replaced) text.emplace_back(v);
    }
    text.insert(text.end(), limits.env.begin(), limits.env.end());
    for (std::string& s : text) envp.push_back(s.data());
    envp.push_back(nullptr);
  }
  cpu_set_t cores;
  rlimit memory{};
  std::vector<std::string> text;
  std::vector<char*> envp;
};

}  // namespace

StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Start(const std::string& command,
                                                            const std::string& working_dir,
                                                            ChildLimits limits) {
  int in[2], out[2], err[2];
  if (pipe2(in, O_CLOEXEC) != 0) return Status::IoError("pipe: " + std::string(strerror(errno)));
  if (pipe2(out, O_CLOEXEC) != 0) {
    close(in[0]);
    close(in[1]);
    return Status::IoError("pipe: " + std::string(strerror(errno)));
  }
  if (pipe2(err, O_CLOEXEC) != 0) {
    for (int fd : {in[0], in[1], out[0], out[1]}) close(fd);
    return Status::IoError("pipe: " + std::string(strerror(errno)));
  }
  // With a process bound, the child waits until it is in its cgroup before it runs anything.
  const std::string cage = limits.max_processes > 0 ? MakeCage(limits.max_processes) : "";
  if (!cage.empty()) {
    // Where its cgroup has the controllers, its cores and memory are held there too (a process
    // that changes its own affinity or maps memory past RLIMIT_AS's reach gains nothing). A
    // cgroup without them keeps the affinity mask and RLIMIT_AS alone.
    if (!limits.cpu_ids.empty()) (void)WriteCgroup(cage + "/cpuset.cpus", IdList(limits.cpu_ids));
    if (limits.memory_bytes > 0) {
      (void)WriteCgroup(cage + "/memory.max", std::to_string(limits.memory_bytes));
    }
  }
  int sync[2] = {-1, -1};
  if (!cage.empty() && pipe2(sync, O_CLOEXEC) != 0) {
    for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) close(fd);
    rmdir(cage.c_str());
    return Status::IoError("pipe: " + std::string(strerror(errno)));
  }
  const char* dir = working_dir.c_str();
  const char* cmd = command.c_str();
  ExecSetup setup(limits);
  const cpu_set_t& cores = setup.cores;
  const bool pin = !limits.cpu_ids.empty();
  const rlimit memory = setup.memory;
  char* const* envp = setup.envp.data();
  const pid_t pid = fork();
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    setpgid(0, 0);
    signal(SIGPIPE, SIG_DFL);
    if (sync[0] >= 0) {
      char go = 0;
      if (read(sync[0], &go, 1) != 1 || go != 'g') _exit(125);
    }
    if (pin && sched_setaffinity(0, sizeof(cores), &cores) != 0) _exit(126);
    if (limits.memory_bytes > 0 && setrlimit(RLIMIT_AS, &memory) != 0) _exit(126);
    if (chdir(dir) != 0) _exit(126);
    if (dup2(in[0], 0) < 0 || dup2(out[1], 1) < 0 || dup2(err[1], 2) < 0) _exit(126);
    const char* argv[] = {"sh", "-c", cmd, nullptr};
    execve("/bin/sh", const_cast<char* const*>(argv), envp);
    _exit(127);
  }
  close(in[0]);
  close(out[1]);
  close(err[1]);
  if (pid < 0) {
    for (int fd : {in[1], out[0], err[0], sync[0], sync[1]}) {
      if (fd >= 0) close(fd);
    }
    if (!cage.empty()) rmdir(cage.c_str());
    return Status::IoError("fork: " + std::string(strerror(errno)));
  }
  setpgid(pid, pid);  // also here: a Kill() before the child ran its own call reaches it
  for (int fd : {in[1], out[0], err[0]}) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
  std::unique_ptr<ChildProcess> child(new ChildProcess(pid, in[1], out[0], err[0], limits, cage));
  if (!cage.empty()) {
    close(sync[0]);
    const bool caged = WriteCgroup(cage + "/cgroup.procs", std::to_string(pid));
    const bool told = caged && write(sync[1], "g", 1) == 1;
    close(sync[1]);
    if (!told) return Status::IoError("cannot put the program in its process-limit cgroup");
  }
  return child;
}

ChildProcess::ChildProcess(pid_t pid, int in, int out, int err, ChildLimits limits,
                           std::string cage)
    : pid_(pid), in_(in), out_(out), err_(err), limits_(limits), cage_(std::move(cage)) {}

int64_t ChildProcess::processes() const {
  if (cage_.empty()) return -1;
  const std::string text = CgroupText(cage_ + "/pids.current");
  return text.empty() ? -1 : std::stoll(text);
}

ChildProcess::~ChildProcess() {
  Kill();
  CloseAll();
}

void ChildProcess::CloseAll() {
  CloseFd(&in_);
  CloseFd(&out_);
  CloseFd(&err_);
}

Status ChildProcess::WriteLine(std::string_view line) {
  if (in_ < 0) return Status::IoError("its input is closed");
  std::string data(line);
  data += '\n';
  // A program that exited makes the write raise SIGPIPE: blocked for this thread and taken back,
  // so it fails this write and not the worker.
  sigset_t pipe_only, old;
  sigemptyset(&pipe_only);
  sigaddset(&pipe_only, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_only, &old);
  size_t written = 0;
  Status result = Status::Ok();
  while (written < data.size()) {
    const ssize_t n = write(in_, data.data() + written, data.size() - written);
    if (n > 0) {
      written += static_cast<size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && errno == EAGAIN) {
      result = Status::Unavailable("it does not read its input");
      break;
    } else {
      result = Status::IoError("it no longer reads its input: " + std::string(strerror(errno)));
      break;
    }
  }
  const timespec zero{0, 0};
  while (sigtimedwait(&pipe_only, nullptr, &zero) > 0) {
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return result;
}

void ChildProcess::CloseInput() { CloseFd(&in_); }

void ChildProcess::KeepStderr(const char* data, size_t n) {
  stderr_tail_.append(data, n);
  if (stderr_tail_.size() > limits_.stderr_tail_bytes) {
    stderr_tail_.erase(0, stderr_tail_.size() - limits_.stderr_tail_bytes);
  }
}

void ChildProcess::Pump(double timeout_seconds) {
  pollfd fds[2];
  nfds_t n = 0;
  // Stdout only while what is buffered may still be a line (ReadLine fails it otherwise).
  const bool read_out = !out_closed_ && out_ >= 0 && pending() <= limits_.max_line_bytes;
  if (read_out) fds[n++] = {out_, POLLIN, 0};
  if (err_ >= 0) fds[n++] = {err_, POLLIN, 0};
  if (n == 0) return;
  const int ms = timeout_seconds <= 0 ? 0 : static_cast<int>(timeout_seconds * 1000) + 1;
  if (poll(fds, n, ms) <= 0) return;
  char chunk[65536];
  for (nfds_t i = 0; i < n; ++i) {
    if ((fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
    const bool is_out = fds[i].fd == out_;
    // Stdout up to what one line may hold past what is buffered: a line over the limit is
    // found without reading the rest of it.
    const size_t room = is_out ? limits_.max_line_bytes + 1 - pending() : sizeof(chunk);
    const ssize_t got = read(fds[i].fd, chunk, std::min(sizeof(chunk), room));
    if (got > 0) {
      if (is_out) {
        if (start_ > 0 && start_ >= buffer_.size() / 2) {  // lines taken: drop them in one move
          buffer_.erase(0, start_);
          start_ = 0;
        }
        buffer_.append(chunk, static_cast<size_t>(got));
      } else {
        KeepStderr(chunk, static_cast<size_t>(got));
      }
    } else if (got == 0 || (errno != EAGAIN && errno != EINTR)) {
      if (is_out) {
        out_closed_ = true;
      } else {
        CloseFd(&err_);
      }
    }
  }
}

StatusOr<std::optional<std::string>> ChildProcess::ReadLine(double timeout_seconds) {
  const double deadline = SteadySeconds() + timeout_seconds;
  while (true) {
    const size_t newline = buffer_.find('\n', start_);
    if (newline != std::string::npos && newline - start_ <= limits_.max_line_bytes) {
      std::string line = buffer_.substr(start_, newline - start_);
      start_ = newline + 1;
      return std::optional<std::string>(std::move(line));
    }
    if (pending() > limits_.max_line_bytes) {
      return Status::InvalidArgument("a line of its output is over " +
                                     std::to_string(limits_.max_line_bytes) + " bytes");
    }
    if (out_closed_) {
      if (pending() == 0) return std::optional<std::string>();
      std::string last = buffer_.substr(start_);
      buffer_.clear();
      start_ = 0;
      return std::optional<std::string>(std::move(last));
    }
    const double left = deadline - SteadySeconds();
    if (left <= 0) {
      return Status::Unavailable("no output for " + std::to_string(timeout_seconds) + " s");
    }
    Pump(left);
  }
}

void ChildProcess::Kill() {
  // The group, whether or not its leader is still there: what it started may be.
  kill(-pid_, SIGKILL);
  if (!exit_code_) {
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    exit_code_ = ExitCodeOf(status);
  }
  // And whatever left the group but not its cgroup.
  if (!cage_.empty()) {
    EmptyCage(cage_);
    cage_.clear();
  }
}

std::optional<int> ChildProcess::Wait(double timeout_seconds) {
  const double deadline = SteadySeconds() + timeout_seconds;
  while (!exit_code_) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = ExitCodeOf(status);
      break;
    }
    const double left = deadline - SteadySeconds();
    if (left <= 0) break;
    // Drain what it writes meanwhile (a full pipe would hold it up), 10 ms at a time.
    if (err_ >= 0 || (!out_closed_ && out_ >= 0 && pending() <= limits_.max_line_bytes)) {
      Pump(std::min(left, 0.01));
    } else {
      const timespec pause{0, 10 * 1000 * 1000};
      nanosleep(&pause, nullptr);
    }
  }
  return exit_code_;
}

}  // namespace mcsweep
