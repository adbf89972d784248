/// \file dense_avx512.hpp
/// Double-precision matrix products for AVX-512 processors, chosen at run time: the two products
/// that dominate a PCA build (the Gram matrix X X^T and the basis X^T V). They exist because a BLAS
/// is often pinned to narrower kernels (OPENBLAS_CORETYPE=Haswell on AMD Zen 4/5, where old
/// OpenBLAS builds misbehave) and Eigen compiled for baseline x86-64 uses SSE2; on an AVX-512 core
/// these run about 1.7 times faster than the AVX2 kernels.
///
/// Blocking follows the BLIS/Goto scheme: operands are packed into k-major slivers of 8 doubles
/// (64-byte aligned), and a 24 x 8 register tile (24 zmm accumulators) is updated by a rank-kc
/// product per call. Every entry of a result is summed by one thread in a fixed order, so results
/// do not depend on the thread count. Off x86-64 GCC/Clang, `supported()` is false.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <functional>
#include <memory>
#include <new>

#include "morphage/core/parallel_for.hpp"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(MORPHAGE_NO_AVX512)
#define MORPHAGE_HAVE_AVX512_KERNELS 1
#include <immintrin.h>
#define MORPHAGE_TARGET_AVX512 __attribute__((target("avx512f")))
#endif

namespace morphage {
namespace detail {
namespace avx512 {

/// True when the kernels are compiled in and the processor and OS support AVX-512F.
inline bool supported() noexcept {
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
#else
  return false;
#endif
}

#if defined(MORPHAGE_HAVE_AVX512_KERNELS)

constexpr long kMR = 24;   // register tile rows: three zmm of 8 doubles
constexpr long kNR = 8;    // register tile columns
constexpr long kKC = 256;  // depth of one packed block: a B sliver (kc x 8) stays in L1

/// A 64-byte aligned scratch buffer owned by the calling thread, grown on demand.
inline double* threadScratch(std::size_t doubles) {
  struct Freer {
    void operator()(double* p) const noexcept { std::free(p); }
  };
  thread_local std::unique_ptr<double, Freer> buffer;
  thread_local std::size_t capacity = 0;
  if (doubles > capacity) {
    buffer.reset();
    const std::size_t bytes = (doubles * sizeof(double) + 63) / 64 * 64;
    auto* p = static_cast<double*>(std::aligned_alloc(64, bytes));
    if (!p) throw std::bad_alloc();
    buffer.reset(p);
    capacity = doubles;
  }
  return buffer.get();
}

inline __mmask8 rowMask(long rows) noexcept {
  return rows >= 8 ? __mmask8(0xFF) : rows <= 0 ? __mmask8(0) : __mmask8((1u << rows) - 1u);
}

/// C[0:mr, 0:nr] (=|+=) sum_p a(p) b(p)^T over kc steps: a(p) is 24 doubles read as three groups of
/// 8 at a0, a1, a2 (advancing by `as` per step), b(p) the 8 doubles at b + 8 p. Edges (mr < 24, nr
/// < 8) are handled with masks; the packed operands are zero-padded there.
MORPHAGE_TARGET_AVX512 inline void microKernel(long kc, const double* a0, const double* a1, const double* a2, long as,
                                               const double* b, double* c, long ldc, long mr, long nr,
                                               bool accumulate) {
  __m512d x0[kNR], x1[kNR], x2[kNR];
#pragma GCC unroll 8
  for (int j = 0; j < kNR; ++j) x0[j] = x1[j] = x2[j] = _mm512_setzero_pd();
  for (long p = 0; p < kc; ++p) {
    const __m512d u0 = _mm512_load_pd(a0), u1 = _mm512_load_pd(a1), u2 = _mm512_load_pd(a2);
#pragma GCC unroll 8
    for (int j = 0; j < kNR; ++j) {
      const __m512d v = _mm512_set1_pd(b[j]);
      x0[j] = _mm512_fmadd_pd(u0, v, x0[j]);
      x1[j] = _mm512_fmadd_pd(u1, v, x1[j]);
      x2[j] = _mm512_fmadd_pd(u2, v, x2[j]);
    }
    a0 += as;
    a1 += as;
    a2 += as;
    b += kNR;
  }
  const __mmask8 m0 = rowMask(mr), m1 = rowMask(mr - 8), m2 = rowMask(mr - 16);
#pragma GCC unroll 8
  for (int j = 0; j < kNR; ++j) {
    if (j >= nr) break;
    double* cj = c + j * ldc;
    if (accumulate) {
      x0[j] = _mm512_add_pd(x0[j], _mm512_maskz_loadu_pd(m0, cj));
      x1[j] = _mm512_add_pd(x1[j], _mm512_maskz_loadu_pd(m1, cj + 8));
      x2[j] = _mm512_add_pd(x2[j], _mm512_maskz_loadu_pd(m2, cj + 16));
    }
    _mm512_mask_storeu_pd(cj, m0, x0[j]);
    _mm512_mask_storeu_pd(cj + 8, m1, x1[j]);
    _mm512_mask_storeu_pd(cj + 16, m2, x2[j]);
  }
}

/// Packs rows [i0, i0 + rows) of the column-major A (lda), all k columns, into slivers of 24 rows:
/// sliver s holds, for p = 0..k-1, the 24 doubles A(i0 + 24 s + 0..23, p) (zero-padded).
MORPHAGE_TARGET_AVX512 inline void packRows24(const double* A, long lda, long i0, long rows, long k, double* dst) {
  for (long s = 0; s * kMR < rows; ++s) {
    const long r = std::min(kMR, rows - s * kMR);
    const __mmask8 m0 = rowMask(r), m1 = rowMask(r - 8), m2 = rowMask(r - 16);
    const double* src = A + i0 + s * kMR;
    double* d = dst + s * kMR * k;
    for (long p = 0; p < k; ++p, src += lda, d += kMR) {
      _mm512_store_pd(d, _mm512_maskz_loadu_pd(m0, src));
      _mm512_store_pd(d + 8, _mm512_maskz_loadu_pd(m1, src + 8));
      _mm512_store_pd(d + 16, _mm512_maskz_loadu_pd(m2, src + 16));
    }
  }
}

/// Packs columns [j0, j0 + 8) of rows [p0, p0 + kc) of the column-major B (ldb) into one sliver:
/// for p = 0..kc-1, the 8 doubles B(p0 + p, j0 + 0..7), zero-padded past column `cols`. With
/// `rowOffset`, B(p, j) - rowOffset[p] is packed instead (centring on the fly, same rounding).
/// Eight rows at a time go through an 8 x 8 transpose in registers.
MORPHAGE_TARGET_AVX512 inline void packColumns8(const double* B, long ldb, long p0, long kc, long j0, long cols,
                                                double* dst, const double* rowOffset = nullptr) {
  const long w = std::min(kNR, cols - j0);
  const double* src[kNR];
  for (long j = 0; j < kNR; ++j) src[j] = j < w ? B + p0 + (j0 + j) * ldb : nullptr;
  long p = 0;
  for (; p + 8 <= kc; p += 8) {
    const __m512d off = rowOffset ? _mm512_loadu_pd(rowOffset + p0 + p) : _mm512_setzero_pd();
    __m512d r[8];
#pragma GCC unroll 8
    for (int j = 0; j < 8; ++j) r[j] = src[j] ? _mm512_sub_pd(_mm512_loadu_pd(src[j] + p), off) : _mm512_setzero_pd();
    // r[j] holds column j at rows p..p+7; out[i] must hold row p+i across the 8 columns. (The
    // all-lanes maskz forms: the plain intrinsics trip GCC 12's -Wmaybe-uninitialized.)
    const __mmask8 all = 0xFF;
    __m512d t[8];
#pragma GCC unroll 4
    for (int j = 0; j < 8; j += 2) {
      t[j] = _mm512_maskz_unpacklo_pd(all, r[j], r[j + 1]);      // rows 0 2 4 6 of columns j, j+1
      t[j + 1] = _mm512_maskz_unpackhi_pd(all, r[j], r[j + 1]);  // rows 1 3 5 7
    }
    for (int odd = 0; odd < 2; ++odd) {
      const __m512d s0 = _mm512_maskz_shuffle_f64x2(all, t[odd], t[2 + odd], _MM_SHUFFLE(2, 0, 2, 0));
      const __m512d s1 = _mm512_maskz_shuffle_f64x2(all, t[odd], t[2 + odd], _MM_SHUFFLE(3, 1, 3, 1));
      const __m512d s2 = _mm512_maskz_shuffle_f64x2(all, t[4 + odd], t[6 + odd], _MM_SHUFFLE(2, 0, 2, 0));
      const __m512d s3 = _mm512_maskz_shuffle_f64x2(all, t[4 + odd], t[6 + odd], _MM_SHUFFLE(3, 1, 3, 1));
      double* d = dst + (p + odd) * kNR;
      _mm512_store_pd(d, _mm512_maskz_shuffle_f64x2(all, s0, s2, _MM_SHUFFLE(2, 0, 2, 0)));            // row 0 (1)
      _mm512_store_pd(d + 4 * kNR, _mm512_maskz_shuffle_f64x2(all, s0, s2, _MM_SHUFFLE(3, 1, 3, 1)));  // row 4 (5)
      _mm512_store_pd(d + 2 * kNR, _mm512_maskz_shuffle_f64x2(all, s1, s3, _MM_SHUFFLE(2, 0, 2, 0)));  // row 2 (3)
      _mm512_store_pd(d + 6 * kNR, _mm512_maskz_shuffle_f64x2(all, s1, s3, _MM_SHUFFLE(3, 1, 3, 1)));  // row 6 (7)
    }
  }
  for (; p < kc; ++p)
    for (long j = 0; j < kNR; ++j)
      dst[p * kNR + j] = src[j] ? src[j][p] - (rowOffset ? rowOffset[p0 + p] : 0.0) : 0.0;
}

/// C (m x n) = A (m x k) B (k x n), all column-major. C may be the leading n columns of A's own
/// storage (C == A, ldc == lda, n <= k): each block of rows of A is packed before the same rows of
/// C are written, and no other block reads them, so the product can overwrite its input.
/// `between(done, m)`, when set, is called on the calling thread as row blocks finish, with done
/// increasing and last equal to m (progress; it may throw to cancel, leaving C partly written).
MORPHAGE_TARGET_AVX512 inline void gemm(long m, long n, long k, const double* A, long lda, const double* B, long ldb,
                                        double* C, long ldc, const std::function<void(long, long)>& between = nullptr) {
  if (m <= 0 || n <= 0) return;
  if (k <= 0) {
    for (long j = 0; j < n; ++j) std::fill(C + j * ldc, C + j * ldc + m, 0.0);
    return;
  }
  // B packed once, whole: ceil(n / 8) slivers of k x 8, each split into kc-deep chunks.
  const long nSlivers = (n + kNR - 1) / kNR;
  const long kBlocks = (k + kKC - 1) / kKC;
  const long kc0 = (k + kBlocks - 1) / kBlocks;  // balanced block depth
  std::unique_ptr<double, void (*)(void*)> packedB(
      static_cast<double*>(std::aligned_alloc(64, std::size_t(nSlivers * kNR * k) * sizeof(double) + 64)), std::free);
  if (!packedB) throw std::bad_alloc();
  double* Bp = packedB.get();
  parallel_for(0L, nSlivers, [&](long s) { packColumns8(B, ldb, 0, k, s * kNR, n, Bp + s * kNR * k); });

  // Row blocks of C: 144 rows (six slivers) per block; a block's packed A is 144 x k.
  constexpr long kMC = 6 * kMR;
  const long mBlocks = (m + kMC - 1) / kMC;
  // Progress comes from the calling thread (parallel_for's thread 0) as blocks finish; once it
  // throws, the other threads skip the blocks they have not started.
  std::atomic<long> finished{0};
  std::atomic<bool> stop{false};
  long reported = -1;  // touched by the calling thread only
  parallel_for(0L, mBlocks, [&](long blk) {
    if (stop.load(std::memory_order_relaxed)) return;
    const long i0 = blk * kMC, rows = std::min(kMC, m - i0);
    double* Ap = threadScratch(std::size_t(kMC * k));
    packRows24(A, lda, i0, rows, k, Ap);
    for (long q = 0; q < kBlocks; ++q) {
      const long p0 = q * kc0, kc = std::min(kc0, k - p0);
      for (long s = 0; s < nSlivers; ++s) {
        const double* b = Bp + s * kNR * k + p0 * kNR;
        const long nr = std::min(kNR, n - s * kNR);
        for (long t = 0; t * kMR < rows; ++t) {
          const double* a = Ap + t * kMR * k + p0 * kMR;
          microKernel(kc, a, a + 8, a + 16, kMR, b, C + i0 + t * kMR + s * kNR * ldc, ldc,
                      std::min(kMR, rows - t * kMR), nr, q > 0);
        }
      }
    }
    const long done = finished.fetch_add(1) + 1;
    if (between && onCallingThread()) {
      try {
        reported = std::min(m, done * kMC);
        between(reported, m);
      } catch (...) {
        stop.store(true);
        throw;
      }
    }
  });
  if (between && reported != m) between(m, m);
}

/// Packs rows [i0, i0 + rows) of A = At^T, depth [p0, p0 + kc), into slivers of 24 rows like
/// packRows24, where At is column-major (k x m, ldat): A(i, p) = At(p, i), a column of At per row.
inline void packTransposedRows24(const double* At, long ldat, long i0, long rows, long p0, long kc, double* dst) {
  for (long s = 0; s * kMR < rows; ++s) {
    double* d = dst + s * kMR * kc;
    for (long r = 0; r < kMR; ++r) {
      const long i = s * kMR + r;
      if (i < rows) {
        const double* src = At + p0 + (i0 + i) * ldat;
        for (long p = 0; p < kc; ++p) d[p * kMR + r] = src[p];
      } else {
        for (long p = 0; p < kc; ++p) d[p * kMR + r] = 0.0;
      }
    }
  }
}

/// C (m x n) = At^T B with At column-major k x m (so A = At^T is m x k) and B column-major k x n:
/// the projection of many samples onto a basis (U^T D with D one sample per column), where k is
/// long. Blocked over the depth: per block of kc, B is packed once and shared by the threads,
/// which take the 144-row blocks of C. `bRowOffset` (k), when given, is subtracted from every
/// column of B as it is packed: U^T (D - mean 1^T) without a centred copy of D.
MORPHAGE_TARGET_AVX512 inline void gemmTransposedA(long m, long n, long k, const double* At, long ldat,
                                                   const double* B, long ldb, double* C, long ldc,
                                                   const double* bRowOffset = nullptr) {
  if (m <= 0 || n <= 0) return;
  if (k <= 0) {
    for (long j = 0; j < n; ++j) std::fill(C + j * ldc, C + j * ldc + m, 0.0);
    return;
  }
  constexpr long kc0 = 384, kMC = 6 * kMR;
  const long nSlivers = (n + kNR - 1) / kNR;
  const long mBlocks = (m + kMC - 1) / kMC;
  constexpr long kChunk = 16;
  const long nChunks = (nSlivers + kChunk - 1) / kChunk;
  std::unique_ptr<double, void (*)(void*)> packedB(
      static_cast<double*>(std::aligned_alloc(64, std::size_t(nSlivers * kNR * kc0) * sizeof(double) + 64)), std::free);
  if (!packedB) throw std::bad_alloc();
  double* Bp = packedB.get();
  for (long p0 = 0; p0 < k; p0 += kc0) {
    const long kc = std::min(kc0, k - p0);
    parallel_for(0L, nSlivers,
                 [&](long s) { packColumns8(B, ldb, p0, kc, s * kNR, n, Bp + s * kNR * kc, bRowOffset); });
    // Work units of one row block x up to 16 slivers (128 columns), so few rows still split.
    parallel_for(0L, mBlocks * nChunks, [&](long unit) {
      const long blk = unit / nChunks, s0 = (unit % nChunks) * kChunk, s1 = std::min(nSlivers, s0 + kChunk);
      const long i0 = blk * kMC, rows = std::min(kMC, m - i0);
      double* Ap = threadScratch(std::size_t(kMC * kc0));
      packTransposedRows24(At, ldat, i0, rows, p0, kc, Ap);
      for (long s = s0; s < s1; ++s)
        for (long t = 0; t * kMR < rows; ++t) {
          const double* a = Ap + t * kMR * kc;
          microKernel(kc, a, a + 8, a + 16, kMR, Bp + s * kNR * kc, C + i0 + t * kMR + s * kNR * ldc, ldc,
                      std::min(kMR, rows - t * kMR), std::min(kNR, n - s * kNR), p0 > 0);
        }
    });
  }
}

/// Lower triangle (with the 24 x 8 tiles that cross the diagonal written whole) of the n x n C =
/// A^T A, A column-major k x n (k long: the samples' dimension, n the sample count).
MORPHAGE_TARGET_AVX512 inline void gramLower(long n, long k, const double* A, long lda, double* C, long ldc) {
  if (n <= 0) return;
  // Slivers of 8 columns; padded to whole 24-row tiles so a tile's three groups always exist.
  const long tiles = (n + kMR - 1) / kMR;
  const long slivers = tiles * (kMR / kNR);
  constexpr long kc0 = 384;
  std::unique_ptr<double, void (*)(void*)> packed(
      static_cast<double*>(std::aligned_alloc(64, std::size_t(slivers * kNR * kc0) * sizeof(double) + 64)), std::free);
  if (!packed) throw std::bad_alloc();
  double* P = packed.get();
  if (k <= 0) {
    for (long j = 0; j < n; ++j) std::fill(C + j * ldc + j, C + j * ldc + n, 0.0);
    return;
  }
  const long colSlivers = (n + kNR - 1) / kNR;
  constexpr long kTilesPerBlock = 6, kChunk = 16;
  const long blocks = (tiles + kTilesPerBlock - 1) / kTilesPerBlock, chunks = (colSlivers + kChunk - 1) / kChunk;
  for (long p0 = 0; p0 < k; p0 += kc0) {
    const long kc = std::min(kc0, k - p0);
    // The same packed block serves as both operands: a tile's 24 rows are three 8-column slivers.
    parallel_for(0L, slivers, [&](long s) { packColumns8(A, lda, p0, kc, s * kNR, n, P + s * kNR * kc); });
    // Work units: a block of six tiles (144 rows, whose packed rows stay in L2) times a chunk of
    // 16 column slivers, each sliver reused from L1 across the block's tiles; units past the
    // diagonal are empty, the rest cost about the same, so the threads stay balanced.
    parallel_for(0L, blocks * chunks, [&](long unit) {
      const long blk = unit / chunks, s0 = (unit % chunks) * kChunk;
      const long t0 = blk * kTilesPerBlock, t1 = std::min(tiles, t0 + kTilesPerBlock);
      const long s1 = std::min({colSlivers, s0 + kChunk, (std::min(n, t1 * kMR) + kNR - 1) / kNR});
      for (long s = s0; s < s1; ++s)
        for (long t = std::max(t0, s * kNR / kMR); t < t1; ++t) {  // tiles that reach column 8 s
          const double* a = P + t * (kMR / kNR) * kNR * kc;
          microKernel(kc, a, a + kNR * kc, a + 2 * kNR * kc, kNR, P + s * kNR * kc, C + t * kMR + s * kNR * ldc,
                      ldc, std::min(kMR, n - t * kMR), std::min(kNR, n - s * kNR), p0 > 0);
        }
    });
  }
}

#endif  // MORPHAGE_HAVE_AVX512_KERNELS

}  // namespace avx512
}  // namespace detail
}  // namespace morphage
