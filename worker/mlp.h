// Mlp<T>: a fully connected network trained on batches held as matrix columns, and its Adam
// optimiser. Eigen holds the matrices and vectors and computes the elementwise activations; every
// product runs in worker/kernels, in an order no CPU changes.
//
// A batch is a matrix with one sample per column (features x batch), so every layer is one GEMM:
// Z = W * A + b, computed by worker/kernels in an order that no CPU changes. All parameters live in
// one flat vector (each layer's W column-major, then its b), as do their gradients, so the
// optimiser and the gradient checks see one array. Forward() keeps the activations that Backward()
// needs; buffers are sized once per batch size and reused, so a training step allocates nothing.
//
// An Mlp is used by one thread at a time. The float instantiation is what trainers use; double is
// there for the gradient checks.
#ifndef MCSWEEP_WORKER_MLP_H_
#define MCSWEEP_WORKER_MLP_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/rng.h"
#include "worker/checkpoint.h"
#include "worker/dense_layer.h"

namespace mcsweep {

// From this many columns on, a backward pass sums W^T * delta like every other product (in
// order); below it, in kernels::GemvT's sixteen interleaved sums.
inline constexpr int kGemmBackwardCols = 4;

template <typename T>
class Adam;

template <typename T>
class Mlp {
 public:
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  // `sizes` = {inputs, hidden..., outputs}; `hidden` applies after every layer but the last,
  // `output` after the last. Weights are Glorot-uniform from `rng`, biases zero.
  Mlp(const std::vector<int>& sizes, Activation hidden, Activation output, Rng& rng);

  const std::vector<int>& sizes() const { return sizes_; }
  Activation hidden_activation() const { return layers_.front().act; }  // the output's if none
  Activation output_activation() const { return layers_.back().act; }
  int inputs() const { return sizes_.front(); }
  int outputs() const { return sizes_.back(); }
  int64_t num_params() const { return params_.size(); }
  Vector& params() { return params_; }
  const Vector& params() const { return params_; }
  // d(loss)/d(params) from the last Backward().
  const Vector& grads() const { return grads_; }

  // Runs `input` (inputs x n) through the network, keeping what Backward() needs. Returns the
  // outputs (outputs x n), a view valid until the next Forward().
  Eigen::Map<const Matrix> Forward(const Eigen::Ref<const Matrix>& input);

  // Sets grads() to the gradient of a loss whose gradient with respect to the outputs of the
  // first `grad_output.cols()` columns of the last Forward() is `grad_output` (the other
  // columns contribute nothing). Precondition: a Forward() with at least that many columns.
  void Backward(const Eigen::Ref<const Matrix>& grad_output);

  // Backward() and then adam.Step(params(), grads()), with the same bits, in fewer passes over
  // memory: each layer's update follows its backward product, and for one column the weight
  // gradient is formed inside the update (so grads() then holds the biases' alone).
  void BackwardAdam(const Eigen::Ref<const Matrix>& grad_output, Adam<T>& adam);

  // d(loss)/d(input) of the last Backward(), for those columns (inputs x k).
  const Matrix& InputGrad();

  // Every layer's weights, biases and activation, first to last.
  std::vector<DenseLayer> Dense() const;

  // The weights and biases (all that persists between steps) into and out of a checkpoint; Load
  // fails, changing nothing, unless the checkpoint holds a network of the same shape.
  void Save(CheckpointWriter& w) const;
  bool Load(CheckpointReader& r);

 private:
  struct Layer {
    int in, out;
    int64_t w, b;  // offsets into params_ / grads_
    Activation act;
  };

  Eigen::Map<const Matrix> W(const Layer& l) const {
    return Eigen::Map<const Matrix>(params_.data() + l.w, l.out, l.in);
  }

  // Backward(), and with `adam` its step fused in (BackwardAdam).
  void BackwardImpl(const Eigen::Ref<const Matrix>& grad_output, Adam<T>* adam);
  // out (l.in x k) = W(l)^T * delta (l.out x k): Gemm from kGemmBackwardCols columns on, GemvT
  // below (the shape, never the CPU, picks the order of the sums); then, with a `gate` (the
  // activation `act` gave the layer's input, l.in x k), times the activation's derivative.
  void BackThrough(const Layer& l, const Matrix& delta, int k, const T* gate, Activation act,
                   Matrix* out);

  std::vector<int> sizes_;
  std::vector<Layer> layers_;
  Vector params_;
  Vector grads_;
  std::vector<Matrix> acts_;    // acts_[0] = input, acts_[l + 1] = output of layer l
  std::vector<Matrix> deltas_;  // d(loss)/d(pre-activation) per layer
  Matrix input_grad_;
  Matrix wt_;   // W^T of the layer BackThrough is at
  Matrix dwt_;  // dW^T of a layer with more inputs than outputs
  Vector ones_;
  int backward_cols_ = 0;
};

// Adam (Kingma & Ba), with PyTorch's defaults and bias correction.
template <typename T>
class Adam {
 public:
  explicit Adam(int64_t num_params, T lr, T beta1 = T(0.9), T beta2 = T(0.999), T eps = T(1e-8));

  // params -= lr * m_hat / (sqrt(v_hat) + eps), after folding `grads` into the moments.
  void Step(Eigen::Ref<Eigen::Matrix<T, Eigen::Dynamic, 1>> params,
            const Eigen::Ref<const Eigen::Matrix<T, Eigen::Dynamic, 1>>& grads);

  // One step in parts, for a caller that walks the parameters itself: Begin() once, then
  // Update() (or UpdateOuter(), whose gradient is delta * a^T for an out x in matrix) over every
  // slice of the parameters exactly once; the same bits as Step().
  struct Scale {
    T step, v_scale;
  };
  Scale Begin();
  void Update(const Scale& s, int64_t offset, int64_t n, T* params, const T* grads);
  void UpdateOuter(const Scale& s, int64_t offset, int out, int in, T* params, const T* delta,
                   const T* a);

  int64_t steps() const { return t_; }
  T lr() const { return lr_; }
  // The learning rate of the next steps (a schedule's); the moments are kept.
  void set_lr(T lr) { lr_ = lr; }

  // The moments and step count into and out of a checkpoint (of the same number of parameters).
  void Save(CheckpointWriter& w) const;
  bool Load(CheckpointReader& r);

 private:
  T lr_, beta1_, beta2_, eps_;
  T beta1_pow_ = 1, beta2_pow_ = 1;
  int64_t t_ = 0;
  Eigen::Matrix<T, Eigen::Dynamic, 1> m_, v_;
};

// Whether the products run wider than SSE2 (AVX2 or AVX-512, as kernels::ActiveIsa() chose):
// then Adam's loops run their AVX2 build too.
bool KernelsWiderThanSse2();
// Adam's fused update loop, exposed so a test can check that its AVX2 and baseline builds agree
// bit for bit. `avx2` is ignored unless KernelsWiderThanSse2().
template <typename T>
void AdamKernel(bool avx2, int64_t n, T* p, const T* g, T* m, T* v, T beta1, T beta2, T step,
                T v_scale, T eps);

// A network whole, shape and weights, as a model keeps it (worker/model.h), and back: at most 16
// layers of 1 to 65,536 units each; nullptr when what `r` holds is not such a network.
void SaveNetwork(CheckpointWriter& w, const Mlp<float>& net);
std::unique_ptr<Mlp<float>> LoadNetwork(CheckpointReader& r);

extern template class Mlp<float>;
extern template class Mlp<double>;
extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace mcsweep

#endif  // MCSWEEP_WORKER_MLP_H_
