// A stored agent written out for other runtimes: ONNX (DQN's Q-network; A2C's actor and
// critic), built with the ONNX project's own protobuf definitions (Debian's libonnx-dev) and
// checked by its checker, and npz (every model: numpy's zip of .npy arrays). docs/agents.md
// describes both: the graph's inputs and outputs, the opset, the arrays and their names.
#ifndef MCSWEEP_CLIENT_AGENTS_MODEL_EXPORT_H_
#define MCSWEEP_CLIENT_AGENTS_MODEL_EXPORT_H_

#include <cstdint>
#include <string>

#include "common/status.h"
#include "worker/model.h"

namespace mcsweep {

// The opset the graphs use (its Gemm, Relu, Elu, Tanh, Clip, Gather, ArgMax, Add and Div).
inline constexpr int64_t kOnnxOpset = 13;

// The model as an ONNX graph: input "state" (float, [N, 2]: position, velocity, unscaled: the
// scaling is in the graph); DQN's outputs "q" ([N, 3]) and "action" (int64, [N, 1], the first
// largest Q-value); A2C's "action" ([N, 1], the mean as the environment receives it), "mean",
// and "value" ([N, 1], the critic's). InvalidArgument for a Q-table (it exports as npz).
StatusOr<std::string> ToOnnx(const AgentModel& model);

// The model as an .npz archive (stored, uncompressed).
std::string ToNpz(const AgentModel& model);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_AGENTS_MODEL_EXPORT_H_
