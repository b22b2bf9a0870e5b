#include "worker/mlp.h"

#include <Eigen/Core>
#include <cmath>

#include "worker/kernels/kernels.h"

namespace mcsweep {
namespace {

// Grows `m` to at least rows x cols (never shrinks, so alternating batch sizes do not
// reallocate) and returns its first `cols` columns as a contiguous rows x cols view.
template <typename T>
Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>> Cols(
    Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& m, int rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() < cols) m.resize(rows, std::max<Eigen::Index>(cols, m.cols()));
  return Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>>(m.data(), rows, cols);
}

// ELU in place: ReLU is the products' own epilogue (Forward), the identity nothing.
template <typename Derived>
void ApplyElu(Eigen::MatrixBase<Derived>& z) {
  using T = typename Derived::Scalar;
  z = z.unaryExpr([](T x) { return x > T(0) ? x : std::expm1(x); });
}

// delta *= f'(z), written in terms of the activation a = f(z) that Forward kept.
template <typename D, typename A>
void MultiplyByDerivative(Eigen::MatrixBase<D>& delta, const Eigen::MatrixBase<A>& a,
                          Activation act) {
  using T = typename D::Scalar;
  switch (act) {
    case Activation::kIdentity:
      return;
    case Activation::kRelu:
      delta = delta.binaryExpr(a, [](T d, T x) { return x > T(0) ? d : T(0); });
      return;
    case Activation::kElu:  // f'(z) = 1 for z > 0, e^z = a + 1 otherwise
      delta = delta.binaryExpr(a, [](T d, T x) { return x > T(0) ? d : d * (x + T(1)); });
      return;
  }
}

}  // namespace

template <typename T>
Mlp<T>::Mlp(const std::vector<int>& sizes, Activation hidden, Activation output, Rng& rng)
    : sizes_(sizes) {
  int64_t offset = 0;
  for (size_t i = 0; i + 1 < sizes.size(); ++i) {
    Layer l;
    l.in = sizes[i];
    l.out = sizes[i + 1];
    l.w = offset;
    l.b = offset + int64_t{l.in} * l.out;
    offset = l.b + l.out;
    l.act = i + 2 == sizes.size() ? output : hidden;
    layers_.push_back(l);
  }
  params_ = Vector::Zero(offset);
  grads_ = Vector::Zero(offset);
  for (const Layer& l : layers_) {
    const double limit = std::sqrt(6.0 / (l.in + l.out));
    for (int64_t i = 0; i < int64_t{l.in} * l.out; ++i) {
      params_[l.w + i] = static_cast<T>(rng.Uniform(-limit, limit));
    }
  }
  acts_.resize(layers_.size() + 1);
  deltas_.resize(layers_.size());
}

template <typename T>
Eigen::Map<const typename Mlp<T>::Matrix> Mlp<T>::Forward(const Eigen::Ref<const Matrix>& input) {
  const Eigen::Index n = input.cols();
  Cols(acts_[0], inputs(), n) = input;
  for (size_t i = 0; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    auto out = Cols(acts_[i + 1], l.out, n);
    kernels::GemmArgs<T> g;  // out = W * in + b
    g.m = l.out;
    g.n = static_cast<int>(n);
    g.k = l.in;
    g.a = params_.data() + l.w;
    g.lda = l.out;
    g.b = acts_[i].data();
    g.b_p = 1;
    g.b_j = l.in;
    g.c = out.data();
    g.ldc = l.out;
    g.bias = params_.data() + l.b;
    if (l.act == Activation::kRelu) g.epilogue = kernels::Epilogue::kRelu;
    kernels::Gemm(g);
    if (l.act == Activation::kElu) ApplyElu(out);
  }
  return Eigen::Map<const Matrix>(acts_.back().data(), outputs(), n);
}

template <typename T>
void Mlp<T>::BackThrough(const Layer& l, const Matrix& delta, int k, const T* gate, Activation act,
                         Matrix* out) {
  auto prev = Cols(*out, l.in, k);
  if (k >= kGemmBackwardCols) {
    // prev = W^T * delta with W^T copied first, so that the vectors run along prev's rows.
    wt_ = W(l).transpose();
    kernels::GemmArgs<T> g;
    g.m = l.in;
    g.n = k;
    g.k = l.out;
    g.a = wt_.data();
    g.lda = l.in;
    g.b = delta.data();
    g.b_p = 1;
    g.b_j = l.out;
    g.c = prev.data();
    g.ldc = l.in;
    // delta of the layer below: times the derivative of its activation, in the same pass.
    g.gate = gate;
    if (gate != nullptr && act == Activation::kRelu) g.epilogue = kernels::Epilogue::kReluGrad;
    if (gate != nullptr && act == Activation::kElu) g.epilogue = kernels::Epilogue::kEluGrad;
    kernels::Gemm(g);
  } else {
    // A column or three: copying W^T would cost as much as the product; dot products instead.
    for (int c = 0; c < k; ++c) {
      kernels::GemvTArgs<T> g;
      g.m = l.out;
      g.n = l.in;
      g.a = params_.data() + l.w;
      g.lda = l.out;
      g.x = delta.data() + int64_t{c} * l.out;
      g.y = prev.data() + int64_t{c} * l.in;
      kernels::GemvT(g);
    }
    if (gate != nullptr) {
      MultiplyByDerivative(prev, Eigen::Map<const Matrix>(gate, l.in, k), act);
    }
  }
}

template <typename T>
void Mlp<T>::BackwardImpl(const Eigen::Ref<const Matrix>& grad_output, Adam<T>* adam) {
  typename Adam<T>::Scale scale{};
  if (adam != nullptr) scale = adam->Begin();
  const Eigen::Index k = grad_output.cols();
  backward_cols_ = static_cast<int>(k);
  const int last = static_cast<int>(layers_.size()) - 1;
  {
    auto delta = Cols(deltas_[last], layers_[last].out, k);
    delta = grad_output;
    MultiplyByDerivative(delta, Cols(acts_[last + 1], layers_[last].out, k), layers_[last].act);
  }
  for (int i = last; i >= 0; --i) {
    const Layer& l = layers_[i];
    auto delta = Cols(deltas_[i], l.out, k);
    const auto a_in = Cols(acts_[i], l.in, k);
    // dW = delta * a_in^T, each entry summed over the columns in order, vectorised along the
    // longer of its two sides.
    kernels::GemmArgs<T> g;
    g.k = static_cast<int>(k);
    // With the optimiser and one column, dW is formed inside its pass instead (below).
    const bool outer = adam != nullptr && k == 1;
    if (!outer) {
      if (l.in > l.out) {  // dW^T = a_in * delta^T, then into place
        g.m = l.in;
        g.n = l.out;
        g.a = a_in.data();
        g.lda = l.in;
        g.b = delta.data();
        g.b_p = l.out;
        g.b_j = 1;
        dwt_.resize(l.in, l.out);
        g.c = dwt_.data();
        g.ldc = l.in;
        kernels::Gemm(g);
        Eigen::Map<Matrix>(grads_.data() + l.w, l.out, l.in) = dwt_.transpose();
      } else {
        g.m = l.out;
        g.n = l.in;
        g.a = delta.data();
        g.lda = l.out;
        g.b = a_in.data();
        g.b_p = l.in;
        g.b_j = 1;
        g.c = grads_.data() + l.w;
        g.ldc = l.out;
        kernels::Gemm(g);
      }
    }
    // db = the sum of delta's columns, in order: delta times a column of ones, each term exact.
    if (ones_.size() < k) ones_ = Vector::Ones(k);
    kernels::GemmArgs<T> sum;
    sum.m = l.out;
    sum.n = 1;
    sum.k = static_cast<int>(k);
    sum.a = delta.data();
    sum.lda = l.out;
    sum.b = ones_.data();
    sum.b_p = 1;
    sum.c = grads_.data() + l.b;
    sum.ldc = l.out;
    kernels::Gemm(sum);
    if (i > 0) {
      BackThrough(l, deltas_[i], static_cast<int>(k), a_in.data(), layers_[i - 1].act,
                  &deltas_[i - 1]);
    }
    // The layer's step, now that nothing reads its weights again (BackThrough used them).
    if (adam != nullptr) {
      if (outer) {
        adam->UpdateOuter(scale, l.w, l.out, l.in, params_.data() + l.w, delta.data(), a_in.data());
      } else {
        adam->Update(scale, l.w, int64_t{l.out} * l.in, params_.data() + l.w, grads_.data() + l.w);
      }
      adam->Update(scale, l.b, l.out, params_.data() + l.b, grads_.data() + l.b);
    }
  }
}

template <typename T>
void Mlp<T>::Backward(const Eigen::Ref<const Matrix>& grad_output) {
  BackwardImpl(grad_output, nullptr);
}

template <typename T>
void Mlp<T>::BackwardAdam(const Eigen::Ref<const Matrix>& grad_output, Adam<T>& adam) {
  BackwardImpl(grad_output, &adam);
}

template <typename T>
const typename Mlp<T>::Matrix& Mlp<T>::InputGrad() {
  const Layer& first = layers_.front();
  BackThrough(first, deltas_[0], backward_cols_, nullptr, Activation::kIdentity, &input_grad_);
  input_grad_.conservativeResize(first.in, backward_cols_);
  return input_grad_;
}

template <typename T>
Adam<T>::Adam(int64_t num_params, T lr, T beta1, T beta2, T eps)
    : lr_(lr),
      beta1_(beta1),
      beta2_(beta2),
      eps_(eps),
      m_(Eigen::Matrix<T, Eigen::Dynamic, 1>::Zero(num_params)),
      v_(Eigen::Matrix<T, Eigen::Dynamic, 1>::Zero(num_params)) {}

namespace {

// One parameter's update. Every operation is elementwise and IEEE exact (add, multiply, divide,
// sqrt; no FMA, no approximate reciprocal), so the AVX2 builds of the loops below give the same
// bits as the baseline SSE2 ones: only the speed depends on the CPU.
template <typename T>
inline void AdamElement(T& p, T g, T& m, T& v, T beta1, T beta2, T one_minus_beta1,
                        T one_minus_beta2, T step, T v_scale, T eps) {
  const T mi = beta1 * m + one_minus_beta1 * g;
  const T vi = beta2 * v + one_minus_beta2 * (g * g);
  m = mi;
  v = vi;
  p -= step * mi / (std::sqrt(vi) * v_scale + eps);
}

// One fused pass over the moments and the parameters.
template <typename T>
inline void AdamLoop(int64_t n, T* __restrict p, const T* __restrict g, T* __restrict m,
                     T* __restrict v, T beta1, T beta2, T step, T v_scale, T eps) {
  const T one_minus_beta1 = T(1) - beta1, one_minus_beta2 = T(1) - beta2;
  for (int64_t i = 0; i < n; ++i) {
    AdamElement(p[i], g[i], m[i], v[i], beta1, beta2, one_minus_beta1, one_minus_beta2, step,
                v_scale, eps);
  }
}

// The same over a weight matrix (out x in, column-major) whose gradient is the outer product
// delta * a^T of a one-column batch, each entry formed as the product kernel forms it (+0 plus
// one term), so the gradient is never written out and read back.
template <typename T>
inline void AdamOuterLoop(int out, int in, T* __restrict p, const T* __restrict delta,
                          const T* __restrict a, T* __restrict m, T* __restrict v, T beta1, T beta2,
                          T step, T v_scale, T eps) {
  const T one_minus_beta1 = T(1) - beta1, one_minus_beta2 = T(1) - beta2;
  for (int j = 0; j < in; ++j) {
    const T aj = a[j];
    T* __restrict pj = p + int64_t{j} * out;
    T* __restrict mj = m + int64_t{j} * out;
    T* __restrict vj = v + int64_t{j} * out;
    for (int i = 0; i < out; ++i) {
      AdamElement(pj[i], T(0) + delta[i] * aj, mj[i], vj[i], beta1, beta2, one_minus_beta1,
                  one_minus_beta2, step, v_scale, eps);
    }
  }
}

template <typename T>
__attribute__((target("avx2"))) void AdamLoopAvx2(int64_t n, T* p, const T* g, T* m, T* v, T beta1,
                                                  T beta2, T step, T v_scale, T eps) {
  AdamLoop(n, p, g, m, v, beta1, beta2, step, v_scale, eps);
}

template <typename T>
void AdamLoopBaseline(int64_t n, T* p, const T* g, T* m, T* v, T beta1, T beta2, T step, T v_scale,
                      T eps) {
  AdamLoop(n, p, g, m, v, beta1, beta2, step, v_scale, eps);
}

template <typename T>
__attribute__((target("avx2"))) void AdamOuterLoopAvx2(int out, int in, T* p, const T* delta,
                                                       const T* a, T* m, T* v, T beta1, T beta2,
                                                       T step, T v_scale, T eps) {
  AdamOuterLoop(out, in, p, delta, a, m, v, beta1, beta2, step, v_scale, eps);
}

template <typename T>
void AdamOuterLoopBaseline(int out, int in, T* p, const T* delta, const T* a, T* m, T* v, T beta1,
                           T beta2, T step, T v_scale, T eps) {
  AdamOuterLoop(out, in, p, delta, a, m, v, beta1, beta2, step, v_scale, eps);
}

}  // namespace

// The AVX2 loops where the products run AVX2 or wider: MCSWEEP_KERNELS=sse2 (or SetActiveIsa)
// holds Adam to the baseline loop too.
bool KernelsWiderThanSse2() { return kernels::ActiveIsa() != kernels::Isa::kSse2; }

template <typename T>
void AdamKernel(bool avx2, int64_t n, T* p, const T* g, T* m, T* v, T beta1, T beta2, T step,
                T v_scale, T eps) {
  if (avx2 && KernelsWiderThanSse2()) {
    AdamLoopAvx2(n, p, g, m, v, beta1, beta2, step, v_scale, eps);
  } else {
    AdamLoopBaseline(n, p, g, m, v, beta1, beta2, step, v_scale, eps);
  }
}

template void AdamKernel<float>(bool, int64_t, float*, const float*, float*, float*, float, float,
                                float, float, float);
template void AdamKernel<double>(bool, int64_t, double*, const double*, double*, double*, double,
                                 double, double, double, double);

template <typename T>
typename Adam<T>::Scale Adam<T>::Begin() {
  ++t_;
  beta1_pow_ *= beta1_;
  beta2_pow_ *= beta2_;
  return Scale{lr_ / (T(1) - beta1_pow_), T(1) / std::sqrt(T(1) - beta2_pow_)};
}

template <typename T>
void Adam<T>::Update(const Scale& s, int64_t offset, int64_t n, T* params, const T* grads) {
  AdamKernel(/*avx2=*/true, n, params, grads, m_.data() + offset, v_.data() + offset, beta1_,
             beta2_, s.step, s.v_scale, eps_);
}

template <typename T>
void Adam<T>::UpdateOuter(const Scale& s, int64_t offset, int out, int in, T* params,
                          const T* delta, const T* a) {
  T* m = m_.data() + offset;
  T* v = v_.data() + offset;
  if (KernelsWiderThanSse2()) {
    AdamOuterLoopAvx2(out, in, params, delta, a, m, v, beta1_, beta2_, s.step, s.v_scale, eps_);
  } else {
    AdamOuterLoopBaseline(out, in, params, delta, a, m, v, beta1_, beta2_, s.step, s.v_scale, eps_);
  }
}

template <typename T>
void Adam<T>::Step(Eigen::Ref<Eigen::Matrix<T, Eigen::Dynamic, 1>> params,
                   const Eigen::Ref<const Eigen::Matrix<T, Eigen::Dynamic, 1>>& grads) {
  const Scale s = Begin();
  Update(s, 0, params.size(), params.data(), grads.data());
}

template <typename T>
std::vector<DenseLayer> Mlp<T>::Dense() const {
  std::vector<DenseLayer> out;
  for (const Layer& l : layers_) {
    DenseLayer d;
    d.inputs = l.in;
    d.outputs = l.out;
    d.activation = l.act;
    const Eigen::Map<const Matrix> w = W(l);
    for (int o = 0; o < l.out; ++o) {
      for (int i = 0; i < l.in; ++i) d.weights.push_back(static_cast<float>(w(o, i)));
      d.bias.push_back(static_cast<float>(params_[l.b + o]));
    }
    out.push_back(std::move(d));
  }
  return out;
}

template <typename T>
void Mlp<T>::Save(CheckpointWriter& w) const {
  w.PutArray(params_.data(), static_cast<size_t>(params_.size()));
}

template <typename T>
bool Mlp<T>::Load(CheckpointReader& r) {
  Vector loaded(params_.size());
  if (!r.GetArray(loaded.data(), static_cast<size_t>(loaded.size()))) return false;
  params_ = loaded;
  return true;
}

template <typename T>
void Adam<T>::Save(CheckpointWriter& w) const {
  w.Put(t_);
  w.Put(beta1_pow_);
  w.Put(beta2_pow_);
  w.PutArray(m_.data(), static_cast<size_t>(m_.size()));
  w.PutArray(v_.data(), static_cast<size_t>(v_.size()));
}

template <typename T>
bool Adam<T>::Load(CheckpointReader& r) {
  int64_t t = 0;
  T b1 = 0, b2 = 0;
  Eigen::Matrix<T, Eigen::Dynamic, 1> m(m_.size()), v(v_.size());
  if (!r.Get(&t) || !r.Get(&b1) || !r.Get(&b2) ||
      !r.GetArray(m.data(), static_cast<size_t>(m.size())) ||
      !r.GetArray(v.data(), static_cast<size_t>(v.size()))) {
    return false;
  }
  t_ = t;
  beta1_pow_ = b1;
  beta2_pow_ = b2;
  m_ = m;
  v_ = v;
  return true;
}

void SaveNetwork(CheckpointWriter& w, const Mlp<float>& net) {
  w.PutVector(net.sizes());
  w.Put<uint8_t>(static_cast<uint8_t>(net.hidden_activation()));
  w.Put<uint8_t>(static_cast<uint8_t>(net.output_activation()));
  net.Save(w);
}

std::unique_ptr<Mlp<float>> LoadNetwork(CheckpointReader& r) {
  std::vector<int> sizes;
  uint8_t hidden = 0, output = 0;
  if (!r.GetVector(&sizes, 17) || sizes.size() < 2 || !r.Get(&hidden) || !r.Get(&output) ||
      hidden > static_cast<uint8_t>(Activation::kElu) ||
      output > static_cast<uint8_t>(Activation::kElu)) {
    return nullptr;
  }
  for (const int n : sizes) {
    if (n < 1 || n > 65536) return nullptr;
  }
  // Known before anything is allocated: at most 2^28 (1 GiB of floats), and there, in the bytes
  // left (their count, then the floats). An 87-byte model claiming [2, 16380, 16380, 3] asks for
  // 1 GiB and holds none of it.
  int64_t weights = 0;
  for (size_t i = 1; i < sizes.size(); ++i) weights += int64_t{sizes[i - 1] + 1} * sizes[i];
  if (weights > (int64_t{1} << 28) ||
      static_cast<uint64_t>(weights) * sizeof(float) + sizeof(uint64_t) > r.left()) {
    return nullptr;
  }
  Rng unused(0);
  auto net = std::make_unique<Mlp<float>>(sizes, static_cast<Activation>(hidden),
                                          static_cast<Activation>(output), unused);
  return net->Load(r) ? std::move(net) : nullptr;
}

template class Mlp<float>;
template class Mlp<double>;
template class Adam<float>;
template class Adam<double>;

}  // namespace mcsweep
