// `mcsweep ask` and `mcsweep tell`: a loop of the user's own takes a job of a program's sweep from
// a coordinator and gives its episodes back (docs/protocol.md#ask-and-tell).
#include <fmt/format.h>

#include <fstream>
#include <ostream>
#include <sstream>

#include "client/command_util.h"
#include "client/service/commands.h"
#include "common/file_system.h"
#include "common/transport.h"
#include "common/wire_records.h"
#include "worker/program_protocol.h"

namespace mcsweep {
namespace {

// The largest episodes file tell reads, and the episodes one request carries.
constexpr int64_t kMaxEpisodesFileBytes = int64_t{256} << 20;
constexpr size_t kEpisodesPerTell = 10000;

// The reply to `request` from the coordinator `where` names, or why there is none.
StatusOr<wire::Envelope> Ask(const AskTellWhere& where, const wire::Envelope& request) {
  auto security = LoadClientSecurity(where.keys);
  if (!security.ok()) return security.status();
  auto coordinator = EndpointOrPrivate(where.coordinator);
  if (!coordinator.ok()) return coordinator.status();
  TransportContext ctx;
  auto reply = Request(ctx, *coordinator, request, where.timeout_ms, *security);
  if (!reply.ok()) return reply.status();
  if (reply->has_error()) return FromWireError(reply->error());
  return reply;
}

// The episodes of `path`, the contract's episode lines (docs/programs.md), in order.
StatusOr<std::vector<EpisodeResult>> ReadEpisodes(const std::string& path) {
  auto text = RealFileSystem().ReadFile(path, kMaxEpisodesFileBytes);
  if (!text.ok()) return text.status().WithContext("--episodes " + path);
  std::vector<EpisodeResult> rows;
  std::istringstream lines(*text);
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto parsed = ParseProgramLine(line);
    const std::string where = fmt::format("{}:{}: ", path, number);
    if (!parsed.ok()) return Status::InvalidArgument(where + parsed.status().message());
    const auto* episode = std::get_if<ProgramEpisode>(&*parsed);
    if (episode == nullptr) {
      return Status::InvalidArgument(where + "a checkpoint line; tell takes episodes");
    }
    rows.push_back(AsEpisodeResult(*episode));
  }
  return rows;
}

}  // namespace

int RunAsk(const AskOptions& options, std::ostream& out, std::ostream& err) {
  wire::Envelope req;
  req.mutable_ask()->set_sweep_id(options.sweep_id);
  auto reply = Ask(options.where, req);
  if (!reply.ok()) return Fail(err, "ask", reply.status());
  if (!reply->has_ask_reply()) return Fail(err, "ask", Status::Internal("unexpected reply"));
  const wire::AskReply& r = reply->ask_reply();
  if (r.none()) {
    err << "sweep " << options.sweep_id << ": nothing to ask for now (" << r.why() << ")\n";
    return 1;
  }
  auto params = ProgramParamsAndEpisodes(r.params_json());
  if (!params.ok()) return Fail(err, "ask", params.status());
  AskedJob asked;
  asked.job.job_id = r.job_id();
  asked.job.sweep_id = r.sweep_id();
  asked.job.seed = r.seed();
  asked.job.episodes = params->second;
  asked.job.params_json = params->first;
  asked.attempt = r.attempt();
  asked.ticket = r.ticket();
  asked.timeout_seconds = r.timeout_seconds();
  out << AskedJobLine(asked) << "\n";
  return 0;
}

int RunTell(const TellOptions& options, std::ostream& out, std::ostream& err) {
  auto line = RealFileSystem().ReadFile(options.job_file, 1 << 20);
  if (!line.ok()) return Fail(err, "tell", line.status().WithContext(options.job_file));
  auto asked = ParseAskedJobLine(*line);
  if (!asked.ok()) return Fail(err, "tell", asked.status().WithContext(options.job_file));
  auto rows = ReadEpisodes(options.episodes_file);
  if (!rows.ok()) return Fail(err, "tell", rows.status());
  if (rows->empty()) {
    return Fail(err, "tell",
                Status::InvalidArgument("--episodes " + options.episodes_file + ": no episode"));
  }
  wire::TellReply last;
  for (size_t from = 0; from < rows->size(); from += kEpisodesPerTell) {
    wire::Envelope req;
    wire::TellEpisodes* t = req.mutable_tell();
    t->set_job_id(asked->job.job_id);
    t->set_attempt(asked->attempt);
    t->set_ticket(asked->ticket);
    for (size_t i = from; i < std::min(rows->size(), from + kEpisodesPerTell); ++i) {
      ToWire((*rows)[i], t->add_episodes());
    }
    auto reply = Ask(options.where, req);
    if (!reply.ok()) return Fail(err, "tell", reply.status());
    if (!reply->has_tell_reply()) return Fail(err, "tell", Status::Internal("unexpected reply"));
    last = reply->tell_reply();
  }
  out << fmt::format("job {}: {} episodes stored{}\n", last.job_id(), last.episodes(),
                     last.done() ? "; done" : "");
  return 0;
}

}  // namespace mcsweep
