// Fuzz target: bytes as a checkpoint of a trainer (the first byte chooses which: Q-learning, DQN
// or A2C), restored as a worker restores what another worker sent; when it is taken, the trainer
// trains an episode from it and saves again. A first byte from 0x40 to 0x7f makes the rest a
// line of a user's program's output (worker/program_protocol.h). A hostile checkpoint or line
// must be refused, not crash, hang or take the process's memory. Stored models have a target of
// their own (model_fuzz.cc).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tests/fuzz/fuzz_setup.h"
#include "worker/program_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mcsweep;
  if (size < 1) return 0;
  if (data[0] >= 0x40 && data[0] < 0x80) {
    (void)ParseProgramLine(std::string_view(reinterpret_cast<const char*>(data + 1), size - 1));
    return 0;
  }
  std::unique_ptr<Trainer> trainer = fuzz::SmallTrainer(data[0]);
  if (trainer == nullptr) __builtin_trap();  // the fuzz setup itself is wrong
  const std::string_view checkpoint(reinterpret_cast<const char*>(data + 1), size - 1);
  if (trainer->RestoreCheckpoint(checkpoint).ok()) {
    (void)trainer->TrainEpisode();
    (void)trainer->SaveCheckpoint();
  }
  return 0;
}
