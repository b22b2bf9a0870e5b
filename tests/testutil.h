// Helpers for tests that start the real `mcsweep` binary: run it with arguments, bounded in time,
// and collect its exit code, stdout and stderr. Each call uses its own temporary files, so tests
// may run in parallel.
#ifndef MCSWEEP_TESTS_TESTUTIL_H_
#define MCSWEEP_TESTS_TESTUTIL_H_

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace mcsweep::test {

struct CommandResult {
  int exit_code = -1;  // -1: killed after the timeout or by a signal
  std::string out;
  std::string err;
};

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A fresh directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "mcsweep-test-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A child process running in the background, its stdout and stderr going to files. Killed
// (SIGKILL) by the destructor if still running.
class Process {
 public:
  // `cwd`: the directory it starts in (empty: ours).
  Process(const std::string& binary, const std::vector<std::string>& args,
          const std::filesystem::path& out_path, const std::filesystem::path& err_path,
          const std::filesystem::path& cwd = {})
      : out_path_(out_path), err_path_(err_path) {
    std::vector<std::string> argv_storage{binary};
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      const int out_fd = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err_fd = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int null_fd = open("/dev/null", O_RDONLY);
      dup2(null_fd, 0);
      dup2(out_fd, 1);
      dup2(err_fd, 2);
      if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Process() {
    if (running()) {
      kill(pid_, SIGKILL);
      Wait(std::chrono::seconds(10));
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool running() { return exit_code_ == kRunning && !Reap(false); }
  void Signal(int sig) { kill(pid_, sig); }
  // Waits for the exit; the exit code, or -1 after a signal or the timeout.
  int Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (exit_code_ == kRunning && std::chrono::steady_clock::now() < deadline) {
      if (Reap(false)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_code_ == kRunning ? -1 : exit_code_;
  }
  std::string out() const { return ReadFile(out_path_); }
  std::string err() const { return ReadFile(err_path_); }

  // Waits until stdout holds `prefix` at a line start and returns the rest of that line.
  std::string WaitForLine(const std::string& prefix, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      std::stringstream ss(out());
      std::string line;
      while (std::getline(ss, line)) {
        if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return "";
  }

 private:
  static constexpr int kRunning = -1000;
  bool Reap(bool block) {
    int status = 0;
    const pid_t done = waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (done != pid_) return false;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return true;
  }

  pid_t pid_ = -1;
  int exit_code_ = kRunning;
  std::filesystem::path out_path_, err_path_;
};

// Runs `binary` with `args`, killing it after `timeout`.
inline CommandResult RunCommand(const std::string& binary, const std::vector<std::string>& args,
                                std::chrono::seconds timeout = std::chrono::seconds(120),
                                const std::filesystem::path& cwd = {}) {
  TempDir dir;
  CommandResult result;
  {
    Process p(binary, args, dir.path() / "stdout", dir.path() / "stderr", cwd);
    result.exit_code = p.Wait(timeout);
    if (p.running()) p.Signal(SIGKILL);  // the destructor reaps it
    p.Wait(std::chrono::seconds(10));
    result.out = p.out();
    result.err = p.err();
  }
  return result;
}

#ifdef MCSWEEP_BINARY
// The mcsweep binary the tests run: MCSWEEP_TEST_BINARY when set (tests/tsan_embedded.sh runs
// these tests against a ThreadSanitizer build of it), this build's otherwise.
inline std::string McsweepBinary() {
  const char* given = std::getenv("MCSWEEP_TEST_BINARY");
  return given != nullptr && *given != '\0' ? given : MCSWEEP_BINARY;
}
inline CommandResult RunMcsweep(const std::vector<std::string>& args) {
  return RunCommand(McsweepBinary(), args);
}
// The same, started in the directory `cwd`.
inline CommandResult RunMcsweepIn(const std::filesystem::path& cwd,
                                  const std::vector<std::string>& args) {
  return RunCommand(McsweepBinary(), args, std::chrono::seconds(120), cwd);
}
#endif

// How many times `what` occurs in `text`, overlaps included.
// A clock that moves `step` seconds at each reading, whatever real time does (from `start`); safe
// to read from several threads. For code that takes an injected clock (the worker, a program's
// run): its cadences then depend on how often it reads, not on the machine's speed.
inline std::function<double()> SteppingClock(double step, double start = 0) {
  auto readings = std::make_shared<std::atomic<int64_t>>(0);
  return [=] { return start + step * static_cast<double>(readings->fetch_add(1) + 1); };
}

inline size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

}  // namespace mcsweep::test

#endif  // MCSWEEP_TESTS_TESTUTIL_H_
