// Fuzz target: bytes as a stored model (worker/model.h), checked as a coordinator checks a
// worker's model before storing it and loaded as `mcsweep evaluate`, `play`, `export-model` and
// the dashboard load one from a database. The first byte names the trainer the job claims
// (qlearning, dqn, a2c); when the rest loads as that trainer's agent, it acts, is valued and
// drives an episode. A hostile model must be refused before it takes memory its bytes do not
// hold (tests/fuzz/run.sh gives this target a small malloc limit), not crash or hang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "client/agent_view/agent_run.h"
#include "worker/model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mcsweep;
  if (size < 1) return 0;
  constexpr std::string_view kClaimed[] = {"qlearning", "dqn", "a2c"};  // Trainers()'s order
  const std::string_view claimed = kClaimed[data[0] % 3];
  auto model = LoadModel(std::string_view(reinterpret_cast<const char*>(data + 1), size - 1));
  if (!model.ok() || (*model)->algorithm() != claimed) return 0;
  (void)MapAgent(**model, 4, 4);
  (void)PlayEpisode(**model, CarState{-0.5, 0.0}, 50);
  return 0;
}
