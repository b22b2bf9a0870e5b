// A network's layer as plain numbers: what worker/mlp.h computes with and an exporter reads
// (worker/model.h's ModelParts). No Eigen here, so the model's users compile without it.
#ifndef MCSWEEP_WORKER_DENSE_LAYER_H_
#define MCSWEEP_WORKER_DENSE_LAYER_H_

#include <vector>

namespace mcsweep {

enum class Activation { kIdentity, kRelu, kElu };

// y = activation(weights * x + bias), the weights row-major (outputs x inputs), in single
// precision.
struct DenseLayer {
  int inputs = 0, outputs = 0;
  std::vector<float> weights, bias;
  Activation activation = Activation::kIdentity;
};

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_DENSE_LAYER_H_
