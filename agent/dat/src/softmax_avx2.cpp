// Compiled with -mavx2 -mfma -ffp-contract=off (agent/CMakeLists.txt): softmax.cpp's rows, in
// LibTorch 1.13's order of operations for float on AVX2 (its
// `_vec_softmax_lastdim`, `vec::reduce_all`, `vec::map` and the AVX2
// `vec_reduce_all`), so that every value is the same to the bit. Faster than
// LibTorch's because a row's tail is read and written with masks, where
// LibTorch copies it through a buffer on the stack, and the exponentials are
// summed as they are made. Called only on CPUs with AVX2 and FMA.
#include "softmax_avx2.h"

#include <immintrin.h>
#include <sleef.h>

namespace datnav::dat::detail {
namespace {

// Lanes 0..count-1 set (count in 0..8).
inline __m256i first_lanes(std::int64_t count) {
  const __m256i index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(count)), index);
}

// Vectorized<float>::loadu(p, count): the first count lanes, zeros after.
inline __m256 load_first(const float* p, __m256i mask) { return _mm256_maskload_ps(p, mask); }

// vec::maximum: NaN wherever either operand is NaN.
inline __m256 maximum(__m256 a, __m256 b) {
  return _mm256_or_ps(_mm256_max_ps(a, b), _mm256_cmp_ps(a, b, _CMP_UNORD_Q));
}

// The AVX2 vec_reduce_all: halves, then pairs of pairs, then pairs.
template <typename Op>
inline float reduce_lanes(__m256 v, Op op) {
  v = op(v, _mm256_permute2f128_ps(v, v, 0x1));
  v = op(v, _mm256_shuffle_ps(v, v, 0x4E));
  v = op(v, _mm256_shuffle_ps(v, v, 0xB1));
  return _mm256_cvtss_f32(v);
}

// vec_reduce_all's slow path (n < 8): lane 0 folded with lanes 1..n-1 in turn.
template <typename Op>
inline float reduce_short(__m256 loaded, std::int64_t n, Op op) {
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, loaded);
  __m256 acc = loaded;
  for (std::int64_t i = 1; i < n; ++i) acc = op(acc, _mm256_setr_ps(lanes[i], 0, 0, 0, 0, 0, 0, 0));
  return _mm256_cvtss_f32(acc);
}

}  // namespace

void softmax_rows_avx2(const float* in, float* out, std::int64_t rows, std::int64_t n) {
  if (n <= 0) return;
  const auto add = [](__m256 a, __m256 b) { return _mm256_add_ps(a, b); };
  const auto max = [](__m256 a, __m256 b) { return maximum(a, b); };
  const std::int64_t whole = n - (n % 8), tail = n - whole;
  const __m256i tail_mask = first_lanes(tail);
  for (std::int64_t r = 0; r < rows; ++r) {
    const float* x = in + r * n;
    float* y = out + r * n;
    // vec::reduce_all(maximum, x, n)
    float top;
    if (n < 8) {
      top = reduce_short(load_first(x, tail_mask), n, max);
    } else {
      __m256 acc = _mm256_loadu_ps(x);
      for (std::int64_t d = 8; d < whole; d += 8) acc = max(acc, _mm256_loadu_ps(x + d));
      if (tail > 0)
        acc = _mm256_blendv_ps(acc, max(acc, load_first(x + whole, tail_mask)),
                               _mm256_castsi256_ps(tail_mask));
      top = reduce_lanes(acc, max);
    }
    // vec::map(exp(x - max)), then vec::reduce_all(+, y, n) over what it stored
    const __m256 m = _mm256_set1_ps(top);
    float sum;
    if (n < 8) {
      const __m256 e = Sleef_expf8_u10(_mm256_sub_ps(load_first(x, tail_mask), m));
      _mm256_maskstore_ps(y, tail_mask, e);
      sum = reduce_short(load_first(y, tail_mask), n, add);
    } else {
      __m256 acc = Sleef_expf8_u10(_mm256_sub_ps(_mm256_loadu_ps(x), m));
      _mm256_storeu_ps(y, acc);
      for (std::int64_t d = 8; d < whole; d += 8) {
        const __m256 e = Sleef_expf8_u10(_mm256_sub_ps(_mm256_loadu_ps(x + d), m));
        _mm256_storeu_ps(y + d, e);
        acc = _mm256_add_ps(acc, e);
      }
      if (tail > 0) {
        // the stored tail read back: its lanes past n are zeros, as LibTorch's load gives
        __m256 e = Sleef_expf8_u10(_mm256_sub_ps(load_first(x + whole, tail_mask), m));
        _mm256_maskstore_ps(y + whole, tail_mask, e);
        e = _mm256_and_ps(e, _mm256_castsi256_ps(tail_mask));
        acc = _mm256_blendv_ps(acc, _mm256_add_ps(acc, e), _mm256_castsi256_ps(tail_mask));
      }
      sum = reduce_lanes(acc, add);
    }
    // tmp_sum = 1 / tmp_sum; vec::map(x * tmp_sum)
    const __m256 s = _mm256_set1_ps(1 / sum);
    for (std::int64_t d = 0; d < whole; d += 8)
      _mm256_storeu_ps(y + d, _mm256_mul_ps(_mm256_loadu_ps(y + d), s));
    if (tail > 0)
      _mm256_maskstore_ps(y + whole, tail_mask, _mm256_mul_ps(load_first(y + whole, tail_mask), s));
  }
}

void softmax_backward_rows_avx2(const float* grad, const float* out, float* grad_in,
                                std::int64_t rows, std::int64_t n) {
  if (n <= 0) return;
  const auto add = [](__m256 a, __m256 b) { return _mm256_add_ps(a, b); };
  const std::int64_t whole = n - (n % 8), tail = n - whole;
  const __m256i tail_mask = first_lanes(tail);
  for (std::int64_t r = 0; r < rows; ++r) {
    const float* g = grad + r * n;
    const float* y = out + r * n;
    float* gi = grad_in + r * n;
    // vec::map2_reduce_all(x * y, x + y, grad, out, n); LibTorch's build fuses
    // the multiply and the add of the loop and of the tail (FMA).
    float sum;
    if (n < 8) {
      sum = reduce_short(_mm256_mul_ps(load_first(g, tail_mask), load_first(y, tail_mask)), n, add);
    } else {
      __m256 acc = _mm256_mul_ps(_mm256_loadu_ps(g), _mm256_loadu_ps(y));
      for (std::int64_t d = 8; d < whole; d += 8)
        acc = _mm256_fmadd_ps(_mm256_loadu_ps(g + d), _mm256_loadu_ps(y + d), acc);
      if (tail > 0) {
        const __m256 folded = _mm256_fmadd_ps(load_first(g + whole, tail_mask),
                                              load_first(y + whole, tail_mask), acc);
        acc = _mm256_blendv_ps(acc, folded, _mm256_castsi256_ps(tail_mask));
      }
      sum = reduce_lanes(acc, add);
    }
    // vec::map2((x - sum) * y, grad_in, grad, out, n)
    const __m256 s = _mm256_set1_ps(sum);
    for (std::int64_t d = 0; d < whole; d += 8)
      _mm256_storeu_ps(
          gi + d, _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(g + d), s), _mm256_loadu_ps(y + d)));
    if (tail > 0)
      _mm256_maskstore_ps(gi + whole, tail_mask,
                          _mm256_mul_ps(_mm256_sub_ps(load_first(g + whole, tail_mask), s),
                                        load_first(y + whole, tail_mask)));
  }
}

}  // namespace datnav::dat::detail
