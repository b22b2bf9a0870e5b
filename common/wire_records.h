// The one conversion of mcsweep's records to and from the protocol's messages
// (proto/mcsweep.proto): episodes, jobs' rows, objectives, sweeps' counts, lineage steps. What
// comes from a peer is checked here where a record has rules (an objective). Pure functions.
#ifndef MCSWEEP_COMMON_WIRE_RECORDS_H_
#define MCSWEEP_COMMON_WIRE_RECORDS_H_

#include <cstdint>
#include <optional>

#include "common/episode.h"
#include "common/objective.h"
#include "common/records.h"
#include "proto/mcsweep.pb.h"

namespace mcsweep {

void ToWire(const EpisodeResult& e, wire::Episode* out);
EpisodeResult FromWire(const wire::Episode& e);
void ToWire(const JobResult& j, wire::JobRow* out);
JobResult FromWire(const wire::JobRow& j);
// A peer's objective: nullopt when it is not one (an unknown kind, a window below 1, a metric
// name without kind metric or the other way round, a name no program may report, an unknown
// over_seeds).
void ToWire(const Objective& o, wire::Objective* out);
std::optional<Objective> FromWire(const wire::Objective& o);
void ToWire(const SweepCounts& c, wire::SweepStatus* out);
SweepCounts FromWire(const wire::SweepStatus& s);
void ToWire(const LineageStep& s, wire::LineageRow* out);
LineageStep FromWire(int64_t sweep_id, const wire::LineageRow& r);

}  // namespace mcsweep

#endif  // MCSWEEP_COMMON_WIRE_RECORDS_H_
