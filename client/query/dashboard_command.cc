// mcsweep dashboard: the dashboard server (client/dashboard/) on a results database.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "client/command_util.h"
#include "client/dashboard/dashboard.h"
#include "client/query/commands.h"

namespace mcsweep {
namespace {

// The token: the file's text without surrounding whitespace. A regular file of at most 4 KiB.
StatusOr<std::string> ReadToken(const std::string& path, const std::string& flag) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::is_regular_file(status)) {
    return Status::InvalidArgument(flag + " " + path + ": not a readable file");
  }
  if (std::filesystem::file_size(path, ec) > 4096 || ec) {
    return Status::InvalidArgument(flag + " " + path + ": larger than 4 KiB");
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  const size_t first = token.find_first_not_of(" \t\r\n");
  const size_t last = token.find_last_not_of(" \t\r\n");
  token = first == std::string::npos ? "" : token.substr(first, last - first + 1);
  if (token.empty()) return Status::InvalidArgument(flag + " " + path + ": empty");
  return token;
}

}  // namespace

StatusOr<std::unique_ptr<DashboardServer>> OpenDashboard(const std::string& db,
                                                         const std::string& listen,
                                                         const std::string& token_file,
                                                         std::ostream& out, bool coordinator,
                                                         const ModelSizeFn& model_size) {
  DashboardOptions d;
  d.db = db;
  d.model_size = model_size;
  d.listen = listen;
  if (coordinator) {
    d.listen_flag = "--http";
    d.token_flag = "--http-token-file";
  }
  if (!token_file.empty()) {
    auto token = ReadToken(token_file, d.token_flag);
    if (!token.ok()) return token.status();
    d.token = *token;
  }
  auto server = DashboardServer::Create(d);
  if (!server.ok()) return server.status();
  auto port = (*server)->Bind();
  if (!port.ok()) return port.status();
  const std::string host = listen.substr(0, listen.rfind(':'));
  out << "dashboard on http://" << host << ":" << *port << "/" << std::endl;
  return server;
}

int RunDashboard(const DashboardCommandOptions& options, const std::atomic<bool>& stop,
                 std::ostream& out, std::ostream& err) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(options.db, ec)) {
    return Fail(err, "dashboard",
                Status::InvalidArgument("--db " + options.db + ": no such database file"));
  }
  auto server =
      OpenDashboard(options.db, options.listen, options.token_file, out, false, options.model_size);
  if (!server.ok()) return Fail(err, "dashboard", server.status());
  const Status s = (*server)->Serve(stop);
  if (!s.ok()) return Fail(err, "dashboard", s);
  return 0;
}

}  // namespace mcsweep
