// QueryService: the read-only requests a client sends a coordinator (a sweep's results, a job's
// episodes, a PBT sweep's lineage), answered from the results database's read model
// (common/database/results_reader.h). It changes nothing and knows no worker: the coordinator
// routes these requests here and sends back what it says.
#ifndef MCSWEEP_COORDINATOR_QUERY_SERVICE_H_
#define MCSWEEP_COORDINATOR_QUERY_SERVICE_H_

#include <optional>

#include "common/database/results_reader.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

class QueryService {
 public:
  // The largest pages it sends: episodes of about 60 bytes, lineage steps with parameters of
  // about 200 (about 1.2 and 2.5 MB, well under the frame limit).
  static constexpr int64_t kMaxEpisodesPage = 20000;
  static constexpr int64_t kMaxResultsPage = 20000;  // expansion positions a results reply
  static constexpr int64_t kMaxLineagePage = 10000;

  explicit QueryService(ResultsReader& reader) : reader_(reader) {}

  // The reply to `request` (an Error for a bad one or a failed read: NOT_FOUND for what is not
  // there, BAD_REQUEST for a request that cannot be, INTERNAL for the rest); nullopt when it is
  // none of the queries answered here.
  std::optional<wire::Envelope> Answer(const wire::Envelope& request);

 private:
  wire::Envelope Results(const wire::ResultsQuery& q);
  wire::Envelope Episodes(const wire::EpisodesQuery& q);
  wire::Envelope Lineage(const wire::LineageQuery& q);

  ResultsReader& reader_;
};

// An Error reply.
wire::Envelope ErrorReply(wire::Error::Code code, const std::string& message);
// The Error reply to a failed read: NOT_FOUND for NotFound, INTERNAL for anything else.
wire::Envelope QueryErrorReply(const Status& status);

}  // namespace mcsweep

#endif  // MCSWEEP_COORDINATOR_QUERY_SERVICE_H_
