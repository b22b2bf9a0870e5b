// Fuzz target: bytes as a sweep file, along the path `mcsweep run` and a coordinator's submit
// take: parsed and validated, its identity, and its expansion into jobs (each held to the memory
// estimate). Anything may be refused; nothing may crash, hang or exhaust memory.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/sweep_expansion.h"
#include "common/sweep_identity.h"
#include "tests/fuzz/fuzz_setup.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mcsweep;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto spec = ParseSweepSpec(text, "fuzz.yaml", fuzz::Algorithms());
  if (!spec.ok()) return 0;
  (void)CanonicalSpec(*spec);
  (void)spec->JobCount();
  // A few thousand jobs at most per input, so each runs quickly; the limit itself is checked
  // before anything is expanded.
  auto jobs = ExpandSweep(*spec, "fuzz.yaml", fuzz::Algorithms(), 2000, fuzz::MemoryCheck());
  if (jobs.ok()) {
    for (const JobSpec& job : *jobs) (void)job.params.ToJson();
  }
  return 0;
}
