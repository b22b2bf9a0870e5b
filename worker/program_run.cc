#include "worker/program_run.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <memory>

#include "worker/child_process.h"

namespace mcsweep {
namespace {

namespace fs = std::filesystem;

// The first bytes of a line, printable, for a reason.
std::string Excerpt(const std::string& line) {
  std::string out;
  for (const char c : line.substr(0, 60)) out += (c >= 32 && c < 127) ? c : '?';
  return "'" + out + (line.size() > 60 ? "...'" : "'");
}

// The bytes of a file the program named (`what`: "checkpoint", "artifact"), read through one
// descriptor that was opened without following a link or waiting for a FIFO's writer and is
// checked itself: a regular file, inside the job's directory wherever its path's links lead,
// within `limit` bytes. Checking the path and then opening it again would read whatever the
// program put there in between. `path` becomes the file's real path.
Status ReadNamedFile(const ProgramRunOptions& o, const std::string& what, int64_t limit,
                     std::string* path, std::string* out) {
  std::error_code ec;
  const fs::path dir = fs::weakly_canonical(o.working_dir, ec);
  const fs::path file = fs::path(*path).is_absolute() ? fs::path(*path) : dir / *path;
  const std::string its = "its " + what + " " + Excerpt(*path);
  const int fd = open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0)
    return Status::InvalidArgument(its + " is not there (or a link, which is not followed)");
  const struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  struct stat st {};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    return Status::InvalidArgument(its + " is not a regular file");
  }
  const fs::path real = fs::read_symlink("/proc/self/fd/" + std::to_string(fd), ec);
  const std::string d = dir.string() + "/";
  if (ec || real.string().compare(0, d.size(), d) != 0) {
    return Status::InvalidArgument(its + " is not inside the job's directory");
  }
  const std::string bound = std::to_string(limit) + " bytes (the most a job keeps of one)";
  if (st.st_size > limit) return Status::InvalidArgument(its + " is over " + bound);
  // It may grow as it is read: one byte past the limit says so.
  std::string bytes(static_cast<size_t>(limit) + 1, '\0');
  size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::IoError(its + " is unreadable");
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  if (static_cast<int64_t>(got) > limit)
    return Status::InvalidArgument(its + " grew past " + bound);
  bytes.resize(got);
  *path = real.string();
  *out = std::move(bytes);
  return Status::Ok();
}

class Run {
 public:
  Run(const ProgramRunOptions& o, const std::function<bool(const ProgramEpisode&)>& on_episode,
      const std::function<Status(const ProgramCheckpoint&)>& on_checkpoint,
      const std::atomic<bool>* stop)
      : o_(o), on_episode_(on_episode), on_checkpoint_(on_checkpoint), stop_(stop) {
    result_.episodes = o.first_episode;
  }

  ProgramRunResult Go() {
    ChildLimits limits;
    limits.max_line_bytes = o_.max_line_bytes;
    limits.max_processes = o_.max_processes;
    limits.cpu_ids = o_.cpu_ids;
    limits.memory_bytes = o_.memory_bytes;
    limits.env = o_.env;
    auto child = ChildProcess::Start(o_.command, o_.working_dir, limits);
    if (!child.ok()) return Fail(child.status(), RunFault::kCannotStart);
    child_ = std::move(child).value();
    // A program that exits at once closes its stdin: its exit code says more than the write.
    (void)child_->WriteLine(ProgramJobLine(o_.job));
    if (o_.stop_after > 0) (void)child_->WriteLine(StopAfterLine(o_.stop_after));
    return Loop();
  }

 private:
  int64_t target() const {
    return o_.stop_after > 0 && o_.stop_after < o_.job.episodes ? o_.stop_after : o_.job.episodes;
  }

  ProgramRunResult Fail(const Status& why, RunFault fault) {
    if (child_) {
      child_->Kill();
      result_.stderr_tail = child_->stderr_tail();
    }
    result_.status = why;
    result_.fault = fault;
    return result_;
  }

  ProgramRunResult Loop() {
    double heard = o_.clock();
    double window = heard;
    int64_t window_bytes = 0;
    double stop_deadline = 0;  // after its last episode: how long it has left to exit
    double asked = heard;      // the last checkpoint request
    while (true) {
      if (stop_ != nullptr && stop_->load()) {
        return Fail(Status::Unavailable("the worker is stopping"), RunFault::kProgram);
      }
      if (o_.checkpoint_every_seconds > 0 && o_.clock() - asked >= o_.checkpoint_every_seconds) {
        asked = o_.clock();
        (void)child_->WriteLine(CheckpointRequestLine());  // one that exited says so on its own
      }
      if (result_.episodes >= target() && stop_deadline == 0) {
        stop_deadline = o_.clock() + o_.exit_grace_seconds;
      }
      if (stop_deadline > 0 && o_.clock() > stop_deadline) return Ended();  // it kept going
      auto line = child_->ReadLine(0.1);
      if (!line.ok() && line.status().code() == Status::Code::kUnavailable) {
        // With all its episodes it has its exit grace, whatever the sweep's timeout says.
        if (stop_deadline == 0 && o_.clock() - heard > o_.timeout_seconds) {
          return Fail(Status::InvalidArgument(fmt::format(
                          "no output for {:g} s (the sweep's timeout)", o_.timeout_seconds)),
                      RunFault::kProgram);
        }
        continue;
      }
      if (!line.ok()) {
        return Fail(Status::InvalidArgument("line " + std::to_string(lines_ + 1) + ": " +
                                            line.status().message()),
                    RunFault::kContract);
      }
      if (!line->has_value()) return Exited();
      ++lines_;
      heard = o_.clock();
      if (heard - window >= 1.0) {
        window = heard;
        window_bytes = 0;
      }
      window_bytes += static_cast<int64_t>((*line)->size()) + 1;
      if (window_bytes > o_.max_bytes_per_second) {
        return Fail(
            Status::InvalidArgument("it wrote more than " +
                                    std::to_string(o_.max_bytes_per_second) + " bytes in a second"),
            RunFault::kContract);
      }
      if (Status s = Take(**line, lines_); !s.ok()) return Fail(s, RunFault::kContract);
      if (stopped_by_caller_) return Ended();
    }
  }

  Status Take(const std::string& text, int64_t line_number) {
    auto parsed = ParseProgramLine(text);
    if (!parsed.ok()) {
      return Status::InvalidArgument("line " + std::to_string(line_number) + ": " +
                                     parsed.status().message() + ": " + Excerpt(text));
    }
    if (auto* c = std::get_if<ProgramCheckpoint>(&*parsed)) {
      if (c->episode + 1 != result_.episodes) {
        return Status::InvalidArgument("line " + std::to_string(line_number) +
                                       ": a checkpoint after episode " +
                                       std::to_string(c->episode) + ", but " +
                                       std::to_string(result_.episodes) + " episodes came");
      }
      MCSWEEP_RETURN_IF_ERROR(
          ReadNamedFile(o_, "checkpoint", o_.max_checkpoint_bytes, &c->path, &c->bytes));
      MCSWEEP_RETURN_IF_ERROR(on_checkpoint_(*c));
      result_.checkpoint = ProgramCheckpoint{c->path, c->episode, {}};
      return Status::Ok();
    }
    if (auto* a = std::get_if<ProgramArtifactFile>(&*parsed)) {
      if (a->episode + 1 != result_.episodes) {
        return Status::InvalidArgument("line " + std::to_string(line_number) +
                                       ": an artifact after episode " + std::to_string(a->episode) +
                                       ", but " + std::to_string(result_.episodes) +
                                       " episodes came");
      }
      MCSWEEP_RETURN_IF_ERROR(
          ReadNamedFile(o_, "artifact", o_.max_artifact_bytes, &a->path, &a->bytes));
      result_.artifact = std::move(*a);
      return Status::Ok();
    }
    const auto& e = std::get<ProgramEpisode>(*parsed);
    if (result_.episodes >= target()) return Status::Ok();  // past its rung: not taken
    if (e.episode != result_.episodes) {
      return Status::InvalidArgument("line " + std::to_string(line_number) + ": episode " +
                                     std::to_string(e.episode) + " out of order (expected " +
                                     std::to_string(result_.episodes) + ")");
    }
    ++result_.episodes;
    if (!on_episode_(e)) stopped_by_caller_ = true;
    return Status::Ok();
  }

  // Its stdout closed: it exits now, or is made to.
  ProgramRunResult Exited() {
    const std::optional<int> code = child_->Wait(5);
    result_.stderr_tail = child_->stderr_tail();
    if (!code) {
      return Fail(Status::InvalidArgument("it closed its output and did not exit"),
                  RunFault::kProgram);
    }
    if (*code != 0) {
      // The shell's "cannot execute" and "not found", before the program said anything.
      const bool not_here = (*code == 126 || *code == 127) && lines_ == 0;
      return Fail(
          Status::InvalidArgument("it exited with code " + std::to_string(*code) + " after " +
                                  std::to_string(result_.episodes) + " episodes"),
          not_here ? RunFault::kCannotStart : RunFault::kProgram);
    }
    if (result_.episodes < target()) {
      return Fail(Status::InvalidArgument("it exited after " + std::to_string(result_.episodes) +
                                          " of its " + std::to_string(target()) + " episodes"),
                  RunFault::kContract);
    }
    return result_;
  }

  // It has all it was asked for (or the caller stopped it): ended, whatever it does next.
  ProgramRunResult Ended() {
    child_->Kill();
    result_.stderr_tail = child_->stderr_tail();
    return result_;
  }

  const ProgramRunOptions& o_;
  const std::function<bool(const ProgramEpisode&)>& on_episode_;
  const std::function<Status(const ProgramCheckpoint&)>& on_checkpoint_;
  const std::atomic<bool>* stop_;
  std::unique_ptr<ChildProcess> child_;
  ProgramRunResult result_;
  bool stopped_by_caller_ = false;
  int64_t lines_ = 0;  // read from its stdout
};

}  // namespace

ProgramRunResult RunProgram(const ProgramRunOptions& options,
                            const std::function<bool(const ProgramEpisode&)>& on_episode,
                            const std::function<Status(const ProgramCheckpoint&)>& on_checkpoint,
                            const std::atomic<bool>* stop) {
  return Run(options, on_episode, on_checkpoint, stop).Go();
}

}  // namespace mcsweep
