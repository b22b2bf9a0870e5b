#include "client/command_util.h"

#include <sched.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "client/source_options.h"
#include "common/algorithms/registry.h"
#include "common/program_params.h"
#include "common/sweep_expansion.h"
#include "common/text.h"
#include "common/transport.h"

namespace mcsweep {

int Fail(std::ostream& err, std::string_view command, const Status& status) {
  err << "mcsweep " << command << ": " << status.message() << "\n";
  return status.ExitCode();
}

StatusOr<std::string> ReadSpec(const std::string& path) {
  // The path travels in the submit message (for error messages), whose text must be UTF-8.
  if (FirstNonUtf8(path)) {
    return Status::InvalidArgument(path + ": the sweep file's path is not UTF-8; rename it");
  }
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    return Status::InvalidArgument(path + ": cannot read the sweep file: no such file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    return Status::InvalidArgument(path + ": not a regular file; a sweep file is a YAML file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxSweepFileBytes) {
    return Status::InvalidArgument(path + ": " + std::to_string(size) +
                                   " bytes; a sweep file has at most 1 MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(path + ": cannot read the sweep file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int WriteOutput(const std::string& text, const std::string& path, std::string_view command,
                std::ostream& out, std::ostream& err) {
  if (path.empty()) {
    out << text;
    return 0;
  }
  const Status target = CheckOutPath(path, "--out");
  if (!target.ok()) return Fail(err, command, target);
  std::ofstream file(path, std::ios::trunc);
  if (!(file << text) || !file.flush()) {
    return Fail(err, command, Status::IoError("cannot write " + path));
  }
  out << path << "\n";
  return 0;
}

Status CheckOutPath(const std::string& path, std::string_view option) {
  if (path.empty()) return Status::InvalidArgument(std::string(option) + ": expected a file path");
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    return Status::InvalidArgument(std::string(option) + " " + path +
                                   ": not a regular file; only a file (or nothing) is replaced");
  }
  return Status::Ok();
}

StatusOr<uint64_t> ParseSeedOption(const std::string& text) {
  const auto seed = ParseInt(text);
  if (!seed || *seed < 0) {
    return Status::InvalidArgument("--seed: expected a non-negative integer, got '" + text + "'");
  }
  return static_cast<uint64_t>(*seed);
}

StatusOr<std::string> DatabaseOrDefault(const std::string& given, std::string_view instead) {
  if (!given.empty()) return given;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(kDefaultDatabase, ec)) {
    return Status::InvalidArgument(std::string("no ./") + kDefaultDatabase +
                                   " here (where mcsweep run writes): give " +
                                   std::string(instead));
  }
  return std::string(kDefaultDatabase);
}

std::map<std::string, std::string> RegisteredEnvironments() {
  std::map<std::string, std::string> out;
  for (const AlgorithmSpec& a : Algorithms()) out[a.name] = a.environment;
  return out;
}

JobCheck RegisteredJobCheck() {
  return [](const std::string& algorithm, const ParamSet& params) -> Status {
    // A user's program says nothing of its memory: its worker's operator bounds it.
    if (algorithm == kProgramAlgorithm) return Status::Ok();
    auto spec = FindAlgorithm(algorithm);
    if (!spec.ok()) return spec.status();
    if (!(*spec)->cost) return Status::Ok();
    return CheckJobCost((*spec)->cost(params), kMaxJobBytes, "the limit for one job");
  };
}

StatusOr<std::map<std::string, std::string>> ParsePrograms(const std::vector<std::string>& given) {
  std::map<std::string, std::string> out;
  for (const std::string& g : given) {
    const size_t eq = g.find('=');
    const std::string name = g.substr(0, eq);
    const std::string shown = "--program '" + name.substr(0, kMaxProgramNameBytes) + "'";
    if (eq == std::string::npos) {
      return Status::InvalidArgument(shown +
                                     ": expected NAME=COMMAND (the command that runs the "
                                     "program a sweep file names)");
    }
    if (Status s = CheckProgramName(name); !s.ok()) return s.WithContext(shown);
    const std::string command = g.substr(eq + 1);
    if (command.empty() || command.size() > 4096) {
      return Status::InvalidArgument(shown + ": expected a command of 1 to 4096 bytes");
    }
    if (!out.emplace(name, command).second) {
      return Status::InvalidArgument(shown + ": given twice");
    }
  }
  return out;
}

StatusOr<std::string> EndpointOrPrivate(const std::string& given) {
  if (!given.empty()) return given;
  return PrivateEndpoint();
}

std::optional<std::string> ListeningPrivateCoordinator() {
  auto endpoint = PrivateEndpoint();
  if (!endpoint.ok()) return std::nullopt;
  const std::string path = endpoint->substr(std::string_view("ipc://").size());
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.size() >= sizeof(address.sun_path)) return std::nullopt;
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::nullopt;
  const bool listening =
      connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  close(fd);
  if (!listening) return std::nullopt;
  return *endpoint;
}

int DefaultThreads(int requested) {
  if (requested > 0) return requested;
  // The CPUs this process may run on (a Slurm allocation, taskset, a container's cpuset), else
  // the machine's.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0 && CPU_COUNT(&allowed) > 0) {
    return CPU_COUNT(&allowed);
  }
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

Status FromWireError(const wire::Error& e) {
  switch (e.code()) {
    case wire::Error::BAD_REQUEST:
      return Status::InvalidArgument(e.message());
    case wire::Error::NOT_FOUND:
      return Status::NotFound(e.message());
    default:
      return Status::Internal(e.message());
  }
}

std::string WarmStartNote(const wire::SubmitReply& r) {
  if (r.warm_trials() == 0 && r.warm_skipped() == 0) return "";
  std::string note = "; its search starts from " + Plural(r.warm_trials(), "scored configuration");
  if (r.warm_skipped() > 0) {
    note += " (" + std::to_string(r.warm_skipped()) + " skipped; the first: " + r.skip_note() + ")";
  }
  return note;
}

// Shared by the query side and the service's workers: both talk to a coordinator.
StatusOr<ClientSecurity> LoadClientSecurity(const ClientKeyOptions& options) {
  ClientSecurity security;
  if (options.server_key.empty() && options.key.empty()) return security;
  if (options.server_key.empty() || options.key.empty()) {
    return Status::InvalidArgument(
        "--curve-server-key and --curve-key go together (the coordinator's .pub, our .key)");
  }
  auto server = ReadKeyFile(options.server_key);
  if (!server.ok()) return server.status().WithContext("--curve-server-key");
  auto ours = ReadKeyFile(options.key);
  if (!ours.ok()) return ours.status().WithContext("--curve-key");
  if (ours->secret_key.empty()) {
    return Status::InvalidArgument("--curve-key " + options.key +
                                   ": no secret key (give the .key file, not the .pub)");
  }
  security.server_key = server->public_key;
  security.keys = *ours;
  return security;
}

}  // namespace mcsweep
