// A trained agent as a sweep keeps it: what it needs to act and to be evaluated, and nothing of
// how it learnt (no replay memory, optimiser moments or random streams). Q-learning keeps its
// Q-table and bins; DQN its online network and input scaling; A2C its actor and critic, its
// input scaling and how its actions are applied.
//
// Format: the checkpoint container (worker/checkpoint.h: magic, container version, kind "model",
// length, FNV-1a checksum), whose payload begins with the model format version (kModelVersion)
// and the algorithm's name. A model of another version, of an unknown algorithm, truncated or
// corrupt is refused with a message saying which; a model that loads acts exactly as the trainer
// did when it was saved (the same networks through the same kernels, bit for bit). One thread per
// model.
#ifndef MCSWEEP_WORKER_MODEL_H_
#define MCSWEEP_WORKER_MODEL_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/status.h"
#include "worker/checkpoint.h"
#include "worker/dense_layer.h"
#include "worker/mountain_car.h"

namespace mcsweep {

// 1: the first format.
inline constexpr uint32_t kModelVersion = 1;
// The largest trained model a worker sends with a job's end (half of a 16 MiB frame): a larger
// one is not kept.
inline constexpr size_t kMaxModelBytes = size_t{8} << 20;

// What a model is made of, for exporting it (ONNX, npz): plain numbers, nothing of the classes.
struct ModelParts {
  // Inputs (position, velocity) as the networks see them: (x + input_offset) / input_divisor
  // when scaled, unchanged otherwise.
  bool scaled_inputs = false;
  double input_offset[2] = {kScaledPositionOffset, 0.0};  // ScaledPosition, ScaledVelocity
  double input_divisor[2] = {kScaledPositionDivisor, MountainCarBounds::kMaxSpeed};
  // Q-learning: `bins` bins a dimension, bin = clamp(floor((x - low) * scale), 0, bins - 1) for
  // low -1.2 (position) and -0.07 (velocity); q[(position bin * bins + velocity bin) * 3 + a].
  int bins = 0;
  double position_scale = 0, velocity_scale = 0;
  std::vector<double> q;
  // DQN: one network, "q" (3 Q-values); A2C: "actor" (its mean, then its raw deviation) and
  // "critic" (the value).
  std::vector<std::pair<std::string, std::vector<DenseLayer>>> networks;
  // How the action follows: "argmax" (of the Q-values), or A2C's mean as the environment
  // receives it: "identity", "clip" (to [-1, 1]) or "tanh".
  std::string action;
};

class AgentModel {
 public:
  virtual ~AgentModel() = default;

  // The trainer's name ("qlearning") and its environment ("MountainCar-v0").
  virtual std::string_view algorithm() const = 0;
  virtual std::string_view environment() const = 0;
  // The action the agent takes in `s`: the greedy one (Q-learning, DQN: an action index) or the
  // mean action as the environment receives it (A2C: clipped or squashed as in training).
  virtual double Act(const CarState& s) = 0;
  // Its value of `s`: the largest Q(s, a) (Q-learning, DQN) or the critic's V(s) (A2C).
  virtual double Value(const CarState& s) = 0;
  // Whether training ever updated what it does in `s`: false for a Q-table's bin never visited
  // (its values still the table's zeros, its action the tie-break); a network's every state is.
  virtual bool Learnt(const CarState& /*s*/) { return true; }
  // Its numbers, for an exporter.
  virtual ModelParts Parts() const = 0;
};

// A model's bytes: the header every model starts with, then what `body` writes.
class ModelWriter {
 public:
  explicit ModelWriter(std::string_view algorithm);
  CheckpointWriter& body() { return w_; }
  std::string Finish() const { return w_.Finish("model"); }

 private:
  CheckpointWriter w_;
};

// The agent `bytes` hold; InvalidArgument saying what is wrong otherwise.
StatusOr<std::unique_ptr<AgentModel>> LoadModel(std::string_view bytes);

// Each algorithm's reader of the model body (after the header), in its own file.
StatusOr<std::unique_ptr<AgentModel>> LoadQLearningModel(CheckpointReader& r);
StatusOr<std::unique_ptr<AgentModel>> LoadDqnModel(CheckpointReader& r);
StatusOr<std::unique_ptr<AgentModel>> LoadA2cModel(CheckpointReader& r);

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MODEL_H_
