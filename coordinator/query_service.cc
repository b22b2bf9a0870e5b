#include "coordinator/query_service.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/records.h"
#include "common/wire_records.h"

namespace mcsweep {

wire::Envelope ErrorReply(wire::Error::Code code, const std::string& message) {
  wire::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(message);
  return e;
}

wire::Envelope QueryErrorReply(const Status& status) {
  return ErrorReply(
      status.code() == Status::Code::kNotFound ? wire::Error::NOT_FOUND : wire::Error::INTERNAL,
      status.message());
}

std::optional<wire::Envelope> QueryService::Answer(const wire::Envelope& request) {
  switch (request.body_case()) {
    case wire::Envelope::kResultsQuery:
      return Results(request.results_query());
    case wire::Envelope::kEpisodesQuery:
      return Episodes(request.episodes_query());
    case wire::Envelope::kLineageQuery:
      return Lineage(request.lineage_query());
    default:
      return std::nullopt;
  }
}

wire::Envelope QueryService::Results(const wire::ResultsQuery& q) {
  std::vector<std::pair<std::string, std::string>> where;
  for (const wire::ParamFilter& f : q.where()) where.emplace_back(f.key(), f.value());
  std::optional<Objective> ranked_by;
  if (q.has_ranked_by()) {
    ranked_by = FromWire(q.ranked_by());
    if (!ranked_by) return ErrorReply(wire::Error::BAD_REQUEST, "ranked_by: not an objective");
  }
  if (q.from_index() < 0) return ErrorReply(wire::Error::BAD_REQUEST, "a negative from_index");
  auto last = reader_.LastIndex(q.sweep_id());
  if (!last.ok()) return QueryErrorReply(last.status());
  // A page of positions: under the message limit however large the sweep, each one's rows
  // read with their own episodes only.
  const int64_t from = q.from_index();
  const int64_t to = from > INT64_MAX - kMaxResultsPage ? INT64_MAX : from + kMaxResultsPage;
  auto results = reader_.Results(q.sweep_id(), where, ranked_by, {from, to});
  if (!results.ok()) return QueryErrorReply(results.status());
  auto objectives = reader_.Objectives(q.sweep_id());
  if (!objectives.ok()) return QueryErrorReply(objectives.status());
  wire::Envelope reply;
  wire::ResultsReply* r = reply.mutable_results_reply();
  for (const JobResult& j : *results) ToWire(j, r->add_jobs());
  r->set_next_index(to <= *last ? to : 0);
  for (const Objective& o : *objectives) ToWire(o, r->add_objectives());
  return reply;
}

wire::Envelope QueryService::Episodes(const wire::EpisodesQuery& q) {
  const int64_t limit =
      q.limit() <= 0 ? kMaxEpisodesPage : std::min<int64_t>(q.limit(), kMaxEpisodesPage);
  auto rows = reader_.EpisodesPage(q.job_id(), q.from_episode(), limit);
  if (!rows.ok()) return QueryErrorReply(rows.status());
  wire::Envelope reply;
  wire::EpisodesReply* r = reply.mutable_episodes_reply();
  r->set_job_id(q.job_id());
  for (const EpisodeResult& row : *rows) ToWire(row, r->add_episodes());
  r->set_next_episode(static_cast<int64_t>(rows->size()) < limit ? -1 : rows->back().episode + 1);
  return reply;
}

wire::Envelope QueryService::Lineage(const wire::LineageQuery& q) {
  if (const Status known = reader_.CheckSweep(q.sweep_id()); !known.ok()) {
    return QueryErrorReply(known);
  }
  if (q.offset() < 0) return ErrorReply(wire::Error::BAD_REQUEST, "a negative offset");
  const int64_t limit =
      q.limit() <= 0 ? kMaxLineagePage : std::min<int64_t>(q.limit(), kMaxLineagePage);
  auto steps = reader_.Lineage(q.sweep_id(), q.offset(), limit);
  if (!steps.ok()) return QueryErrorReply(steps.status());
  wire::Envelope reply;
  wire::LineageReply* r = reply.mutable_lineage_reply();
  r->set_sweep_id(q.sweep_id());
  for (const LineageStep& s : *steps) ToWire(s, r->add_steps());
  r->set_next_offset(static_cast<int64_t>(steps->size()) < limit
                         ? -1
                         : q.offset() + static_cast<int64_t>(steps->size()));
  return reply;
}

}  // namespace mcsweep
