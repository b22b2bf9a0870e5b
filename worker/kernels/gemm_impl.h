// The product loops of kernels.h, written once for a vector width: each instruction set's
// translation unit defines MCSWEEP_KERNEL_BYTES (its register width) and includes this file inside
// a namespace of its own, so nothing here is shared between units built with different flags (no
// include guard, no library calls that could be instantiated once for all of them). Only the SSE2
// unit defines MCSWEEP_KERNEL_DOUBLE: products of doubles are built there alone. (A wide unit
// keeps its narrower vectors for the rows left over: handed to the narrower unit instead, they
// lose the wider unit's encoding and registers, and a DQN run took 4% longer.)
//
// Vectors are GCC's vector extensions: `acc + a * b` on them is a multiply and an add in every
// lane, exactly the scalar ones (the build has -ffp-contract=off, and these units -mno-fma).

template <typename T, int kLanes>
struct VecOf {
  typedef T type __attribute__((vector_size(kLanes * sizeof(T))));
};
template <typename T>
struct VecOf<T, 1> {
  using type = T;
};

template <typename T>
inline constexpr int kLanes = MCSWEEP_KERNEL_BYTES / static_cast<int>(sizeof(T));
// The narrowest vector used: an SSE2 register. Rows left over below it go through one vector with
// its upper lanes unused.
template <typename T>
inline constexpr int kMinLanes = 16 / static_cast<int>(sizeof(T));

template <typename V, typename T>
inline V Load(const T* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <typename V, typename T>
inline void Store(T* p, const V& v) {
  __builtin_memcpy(p, &v, sizeof v);
}
// x in every lane. x - (+0) is x for every x, -0 included, and compiles to a broadcast.
template <typename V, typename T>
inline V Splat(T x) {
  return x - V{};
}
// The first `rows` (< the lanes) from p, zero in the others; and back. A copy of a constant size
// for each possible count, so each is a plain load or store.
template <typename V, typename T>
inline V LoadFirst(const T* p, int rows) {
  constexpr int kN = sizeof(V) / sizeof(T);
  V v = {};
#pragma GCC unroll 16
  for (int r = 1; r <= kN; ++r) {
    if (rows == r) {
      __builtin_memcpy(&v, p, r * sizeof(T));
      break;
    }
  }
  return v;
}
template <typename V, typename T>
inline void StoreFirst(T* p, const V& v, int rows) {
  constexpr int kN = sizeof(V) / sizeof(T);
#pragma GCC unroll 16
  for (int r = 1; r <= kN; ++r) {
    if (rows == r) {
      __builtin_memcpy(p, &v, r * sizeof(T));
      break;
    }
  }
}

// The epilogue of kernels.h, lane by lane (for a scalar V, the same expressions on one value).
template <typename V>
inline V Finish(mcsweep::kernels::Epilogue e, V x, V gate) {
  const V zero = {};
  const V one = zero + 1;
  switch (e) {
    case mcsweep::kernels::Epilogue::kNone:
      return x;
    case mcsweep::kernels::Epilogue::kRelu:
      return x > zero ? x : zero;
    case mcsweep::kernels::Epilogue::kReluGrad:
      return gate > zero ? x : zero;
    case mcsweep::kernels::Epilogue::kEluGrad:
      return gate > zero ? x : x * (gate + one);
  }
  return x;
}

// One block of the result: kMr vectors of rows from i0 by kNr columns from j0, each output summed
// over p in order. kFirstRows: one vector, of which only the first `rows` lanes are stored (its A
// panel is padded).
template <typename T, int kVl, int kMr, int kNr, bool kFirstRows>
inline void Block(const mcsweep::kernels::GemmArgs<T>& g, int i0, int j0, int rows) {
  using V = typename VecOf<T, kVl>::type;
  V acc[kMr][kNr];
#pragma GCC unroll 16
  for (int j = 0; j < kNr; ++j) {
#pragma GCC unroll 16
    for (int r = 0; r < kMr; ++r) {
      if (!g.accumulate) {
        acc[r][j] = V{};
      } else if constexpr (kFirstRows) {
        acc[r][j] = LoadFirst<V>(g.c + i0 + (j0 + j) * g.ldc, rows);
      } else {
        acc[r][j] = Load<V>(g.c + i0 + r * kVl + (j0 + j) * g.ldc);
      }
    }
  }
  const T* a = g.a + i0;
  const T* b = g.b + j0 * g.b_j;
  for (int p = 0; p < g.k; ++p, a += g.lda, b += g.b_p) {
    V av[kMr];
#pragma GCC unroll 16
    for (int r = 0; r < kMr; ++r) av[r] = Load<V>(a + r * kVl);
#pragma GCC unroll 16
    for (int j = 0; j < kNr; ++j) {
      const V bv = Splat<V>(b[j * g.b_j]);
#pragma GCC unroll 16
      for (int r = 0; r < kMr; ++r) acc[r][j] = acc[r][j] + av[r] * bv;
    }
  }
#pragma GCC unroll 16
  for (int j = 0; j < kNr; ++j) {
    const std::ptrdiff_t at = i0 + (j0 + j) * g.ldc;
#pragma GCC unroll 16
    for (int r = 0; r < kMr; ++r) {
      V out = acc[r][j];
      if constexpr (kFirstRows) {
        if (g.bias != nullptr) out = out + LoadFirst<V>(g.bias + i0, rows);
        if (g.epilogue != mcsweep::kernels::Epilogue::kNone) {
          out = Finish(g.epilogue, out, g.gate == nullptr ? V{} : LoadFirst<V>(g.gate + at, rows));
        }
        StoreFirst(g.c + at, out, rows);
      } else {
        if (g.bias != nullptr) out = out + Load<V>(g.bias + i0 + r * kVl);
        if (g.epilogue != mcsweep::kernels::Epilogue::kNone) {
          out = Finish(g.epilogue, out, g.gate == nullptr ? V{} : Load<V>(g.gate + at + r * kVl));
        }
        Store(g.c + at + r * kVl, out);
      }
    }
  }
}

// The last `left` (< kNr + 1) columns from j0.
template <typename T, int kVl, int kMr, int kNr, bool kFirstRows>
inline void ColumnTail(const mcsweep::kernels::GemmArgs<T>& g, int i0, int j0, int rows, int left) {
  if constexpr (kNr > 0) {
    if (left == kNr) {
      Block<T, kVl, kMr, kNr, kFirstRows>(g, i0, j0, rows);
    } else {
      ColumnTail<T, kVl, kMr, kNr - 1, kFirstRows>(g, i0, j0, rows, left);
    }
  }
}

template <typename T, int kVl, int kMr, int kNr, bool kFirstRows>
void Columns(const mcsweep::kernels::GemmArgs<T>& g, int i0, int rows) {
  int j = 0;
  for (; j + kNr <= g.n; j += kNr) Block<T, kVl, kMr, kNr, kFirstRows>(g, i0, j, rows);
  if (j < g.n) ColumnTail<T, kVl, kMr, kNr - 1, kFirstRows>(g, i0, j, rows, g.n - j);
}

// The most a padded panel of the last rows holds on the stack (16 KB), in terms of p.
inline constexpr int kPanelDepth = 1024;

// Rows from i on: whole blocks, whole vectors, then narrower vectors down to an SSE2 register,
// whose first lanes take the last rows, from a copy of their A panel padded with zeros (the
// padding's lanes are computed and dropped).
template <typename T, int kVl, int kMr, int kNr>
void Rows(const mcsweep::kernels::GemmArgs<T>& g, int i) {
  for (; i + kMr * kVl <= g.m; i += kMr * kVl) Columns<T, kVl, kMr, kNr, false>(g, i, 0);
  for (; i + kVl <= g.m; i += kVl) Columns<T, kVl, 1, kNr, false>(g, i, 0);
  if (i == g.m) return;
  if constexpr (kVl > kMinLanes<T>) {
    Rows<T, kVl / 2, kMr, kNr>(g, i);
  } else {
    const int rows = g.m - i;
    alignas(64) T panel[kPanelDepth * kVl];
    mcsweep::kernels::GemmArgs<T> t = g;
    t.a = panel;
    t.lda = kVl;
    t.c = g.c + i;
    t.gate = g.gate == nullptr ? nullptr : g.gate + i;
    // Over the depth in slices of the panel; from the second on, each output continues from
    // the sum so far (stored and reloaded exactly); the bias and the epilogue wait for the last.
    for (int p0 = 0; p0 < g.k || p0 == 0; p0 += kPanelDepth) {
      const int depth = g.k - p0 < kPanelDepth ? g.k - p0 : kPanelDepth;
      for (int p = 0; p < depth; ++p) {
        const T* src = g.a + i + (p0 + p) * g.lda;
        for (int l = 0; l < kVl; ++l) panel[p * kVl + l] = l < rows ? src[l] : T(0);
      }
      t.k = depth;
      t.b = g.b + p0 * g.b_p;
      t.accumulate = g.accumulate || p0 > 0;
      const bool last = p0 + kPanelDepth >= g.k;
      t.bias = last && g.bias != nullptr ? g.bias + i : nullptr;
      t.epilogue = last ? g.epilogue : mcsweep::kernels::Epilogue::kNone;
      Columns<T, kVl, 1, kNr, true>(t, 0, rows);
    }
  }
}

template <typename T>
void GemmImpl(const mcsweep::kernels::GemmArgs<T>& g) {
  if (g.m <= 0 || g.n <= 0) return;
  // Register blocks that fit sixteen registers: 2 x 6 or 3 x 4 accumulators for a wide B (3 x 4
  // where its blocks of rows leave fewer rows over), 3 x 3 for a few columns, 6 x 1 (six
  // independent sums to hide the adds' latency) for one. The blocks change no order of sums.
  constexpr int kVl = kLanes<T>;
  if (g.n >= 4 && g.m % (3 * kVl) < g.m % (2 * kVl)) {
    Rows<T, kVl, 3, 4>(g, 0);
  } else if (g.n >= 6) {
    Rows<T, kLanes<T>, 2, 6>(g, 0);
  } else if (g.n >= 2) {
    Rows<T, kLanes<T>, 3, 3>(g, 0);
  } else {
    Rows<T, kLanes<T>, 6, 1>(g, 0);
  }
}

// kJb columns of GemvT from j0: sixteen running sums each, in registers of kVl lanes.
template <typename T, int kVl, int kJb>
void GemvTColumns(const mcsweep::kernels::GemvTArgs<T>& g, int j0) {
  using V = typename VecOf<T, kVl>::type;
  constexpr int kSplit = mcsweep::kernels::kGemvTSplit;
  constexpr int kRegs = kSplit / kVl;
  static_assert(kRegs * kVl == kSplit);
  V s[kJb][kRegs] = {};
  const int whole = g.m / kSplit * kSplit;
  for (int i = 0; i < whole; i += kSplit) {
    V xv[kRegs];
    for (int r = 0; r < kRegs; ++r) xv[r] = Load<V>(g.x + i + r * kVl);
    for (int j = 0; j < kJb; ++j) {
      const T* a = g.a + (j0 + j) * g.lda + i;
      for (int r = 0; r < kRegs; ++r) s[j][r] = s[j][r] + Load<V>(a + r * kVl) * xv[r];
    }
  }
  for (int j = 0; j < kJb; ++j) {
    // The tree: w = 8, 4, ... as whole registers while w spans them, then lane by lane.
    int regs = kRegs;
    while (regs > 1) {
      regs /= 2;
      for (int r = 0; r < regs; ++r) s[j][r] = s[j][r] + s[j][r + regs];
    }
    T t[kVl];
    Store(t, s[j][0]);
    for (int w = kVl / 2; w >= 1; w /= 2) {
      for (int l = 0; l < w; ++l) t[l] = t[l] + t[l + w];
    }
    T sum = t[0];
    const T* a = g.a + (j0 + j) * g.lda;
    for (int i = whole; i < g.m; ++i) sum = sum + a[i] * g.x[i];
    g.y[(j0 + j) * g.incy] = sum;
  }
}

template <typename T>
void GemvTImpl(const mcsweep::kernels::GemvTArgs<T>& g) {
  if (g.n <= 0) return;
  constexpr int kVl =
      kLanes<T> < mcsweep::kernels::kGemvTSplit ? kLanes<T> : mcsweep::kernels::kGemvTSplit;
  // About eight accumulator registers: several columns at once hide the adds' latency.
  constexpr int kJb =
      8 / (mcsweep::kernels::kGemvTSplit / kVl) > 0 ? 8 / (mcsweep::kernels::kGemvTSplit / kVl) : 1;
  int j = 0;
  for (; j + kJb <= g.n; j += kJb) GemvTColumns<T, kVl, kJb>(g, j);
  for (; j < g.n; ++j) GemvTColumns<T, kVl, 1>(g, j);
}

void Gemm(const mcsweep::kernels::GemmArgs<float>& g) { GemmImpl(g); }
void GemvT(const mcsweep::kernels::GemvTArgs<float>& g) { GemvTImpl(g); }
#ifdef MCSWEEP_KERNEL_DOUBLE
void Gemm(const mcsweep::kernels::GemmArgs<double>& g) { GemmImpl(g); }
void GemvT(const mcsweep::kernels::GemvTArgs<double>& g) { GemvTImpl(g); }
#endif

// The FLOP limit of this unit's multiply-and-add: twelve independent chains of acc * x + y, each
// a multiply and an add in every lane, as many as the product loops can issue. Returns a lane of
// the result so that nothing is optimised away. Benchmarks only.
float MulAddPeak(long iterations, float x, float y) {
  using V = VecOf<float, kLanes<float>>::type;
  V acc[12];
  const V xv = Splat<V>(x), yv = Splat<V>(y);
  for (int r = 0; r < 12; ++r) acc[r] = Splat<V>(static_cast<float>(r));
  for (long i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int r = 0; r < 12; ++r) acc[r] = acc[r] * xv + yv;
  }
  V sum = acc[0];
  for (int r = 1; r < 12; ++r) sum = sum + acc[r];
  return sum[0];
}
