// Ask and tell (docs/protocol.md): a client's own loop takes a job of a program's sweep and gives
// its episodes back. The coordinator's side: the job handed out with a ticket, and each tell held
// to that ticket, the job's attempt and the same claims a worker's episodes are held to.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <random>

#include "common/wire_records.h"
#include "coordinator/coordinator.h"

namespace mcsweep {
namespace {

// The most episodes one tell may carry (a job's may come in several).
constexpr int kMaxToldEpisodes = 100000;

// 128 bits from the system's entropy, as 32 hex digits.
std::string NewTicket() {
  std::random_device entropy;
  std::string out;
  for (int i = 0; i < 4; ++i) out += fmt::format("{:08x}", entropy());
  return out;
}

}  // namespace

void Coordinator::OnAsk(const RouterMessage& m, const wire::AskJob& a) {
  const int64_t sweep_id = a.sweep_id();
  auto sweep = store_.GetSweep(sweep_id);
  if (!sweep.ok()) return ReplyError(m, WireCode(sweep.status()), sweep.status().message());
  const std::string name = "sweep " + std::to_string(sweep_id);
  wire::Envelope reply;
  wire::AskReply* r = reply.mutable_ask_reply();
  if (sweep->status != SweepStatus::kActive) {  // the end of an asker's loop, not a mistake
    r->set_none(true);
    r->set_why(name + " has ended (" + std::string(SweepStatusName(sweep->status)) + ")");
    return Reply(m, reply);
  }
  const SweepPlan& plan = planner_.PlanOf(sweep_id);
  if (plan.program.empty()) {
    return ReplyError(m, wire::Error::BAD_REQUEST,
                      name + " runs " + sweep->algorithm +
                          " on workers; ask and tell take the jobs of a program's sweep "
                          "(algorithm: program)");
  }
  if (plan.pauses != nullptr) {
    return ReplyError(
        m, wire::Error::BAD_REQUEST,
        name + " pauses its jobs (" + plan.pauses->Name() + "); ask and tell run whole jobs");
  }
  // Nothing asked for while transitions wait to be written: the store must say it is running.
  if (!FlushTransitions()) {
    return ReplyError(m, wire::Error::INTERNAL, "the database is busy; ask again in a moment");
  }
  const double now = clock_();
  const std::string ticket = NewTicket();
  auto started = jobs_.StartAsked(sweep_id, ticket, now, now + plan.timeout_seconds);
  if (!started.ok()) return ReplyError(m, wire::Error::INTERNAL, started.status().message());
  if (!started->has_value()) {
    r->set_none(true);
    const int64_t running = jobs_.RunningIn(sweep_id);
    r->set_why(running > 0 ? fmt::format("none queued: {} running; a search's next batch comes "
                                         "once they have ended",
                                         running)
                           : std::string("none queued"));
    return Reply(m, reply);
  }
  const wire::JobAssignment& job = (*started)->message;
  r->set_job_id(job.job_id());
  r->set_sweep_id(sweep_id);
  r->set_attempt(job.attempt());
  r->set_params_json(job.params_json());
  r->set_seed(job.seed());
  r->set_episodes(jobs_.Find(job.job_id())->def.episodes);
  r->set_ticket(ticket);
  r->set_timeout_seconds(plan.timeout_seconds);
  spdlog::info("job {} (attempt {}) asked for", job.job_id(), job.attempt());
  Reply(m, reply);
}

void Coordinator::OnTell(const RouterMessage& m, const wire::TellEpisodes& t) {
  const Job* job = jobs_.Asked(t.job_id(), t.attempt(), t.ticket());
  if (job == nullptr) {
    ++invalid_claims_;
    return ReplyError(m, wire::Error::BAD_REQUEST,
                      fmt::format("job {} attempt {} is not asked for with that ticket (it "
                                  "was told its last, or told nothing for its timeout and was "
                                  "queued again, or the coordinator restarted): ask again",
                                  t.job_id(), t.attempt()));
  }
  if (t.episodes_size() > kMaxToldEpisodes) {
    return ReplyError(
        m, wire::Error::BAD_REQUEST,
        fmt::format("{} episodes in one tell; at most {}", t.episodes_size(), kMaxToldEpisodes));
  }
  std::vector<EpisodeResult> rows;
  rows.reserve(static_cast<size_t>(t.episodes_size()));
  for (const wire::Episode& ep : t.episodes()) rows.push_back(FromWire(ep));
  if (const Status claim = CheckBatchClaim(BoundsOf(*job), rows); !claim.ok()) {
    ++invalid_claims_;
    return ReplyError(m, wire::Error::BAD_REQUEST, claim.message());
  }
  if (!rows.empty() && rows.front().episode > job->episodes_stored) {
    return ReplyError(m, wire::Error::BAD_REQUEST,
                      fmt::format("episode {} told before episode {}", rows.front().episode,
                                  job->episodes_stored));
  }
  if (const Status replay = CheckReplay(store_, job->def.id, job->episodes_stored, rows);
      !replay.ok()) {
    return ReplyError(m, wire::Error::BAD_REQUEST, replay.message());
  }
  int64_t inserted = 0;
  if (!rows.empty()) {
    Status s = store_.Begin();
    auto n = s.ok() ? store_.InsertEpisodes(job->def.id, rows) : StatusOr<int64_t>(s);
    s = n.ok() ? store_.Commit() : n.status();
    if (!s.ok()) {
      store_.Rollback();
      ++store_failures_;
      return ReplyError(m, wire::Error::INTERNAL,
                        "storing them failed (" + s.message() + "); tell them again");
    }
    inserted = *n;
  }
  const int64_t job_id = job->def.id;
  jobs_.SawSteps(job_id, rows, inserted);
  jobs_.EpisodesStored(job_id, inserted);
  const bool done = job->episodes_stored >= job->def.episodes;  // all of them: done
  jobs_.Told(job_id, clock_() + planner_.PlanOf(job->def.sweep_id).timeout_seconds, done);
  wire::Envelope reply;
  wire::TellReply* r = reply.mutable_tell_reply();
  r->set_job_id(job_id);
  r->set_stored(inserted);
  r->set_episodes(jobs_.Find(job_id)->episodes_stored);
  r->set_done(done);
  Reply(m, reply);
}

}  // namespace mcsweep
