/// \file rbf_kernel_columns.hpp
/// Columns of the RBF kernel matrix K_ij = exp(-gamma ||x_i - x_j||^2) in float, as the
/// nu-SVR solver consumes them. Squared norms are precomputed and a column is evaluated as
/// exp(-gamma (|x_i|^2 + |x_j|^2 - 2 x_i.x_j)) for all j at once with a matrix-vector product.
/// When the whole l x l matrix fits in the memory budget it is computed up front with one matrix
/// product (the fast path for model-sized problems such as 773 faces); otherwise columns are kept
/// in a least-recently-used cache of the budget's size (what LIBSVM does, one column at a time).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <list>
#include <memory>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"

namespace morphage {

/// Kernel columns of l samples; `column(i)` returns a pointer to l floats, valid until the next
/// call in cache mode (and for the object's lifetime in full mode).
class RBFKernelColumns {
public:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// X: samples as rows (l x d), referenced (must outlive this object). gamma > 0.
  /// memoryBytes: budget for kernel values; the full matrix is precomputed when it fits.
  RBFKernelColumns(const RowMatrix& X, double gamma, std::size_t memoryBytes)
      : X_(X), gamma_(gamma), l_(X.rows()) {
    sq_.resize(l_);
    // Same value LIBSVM uses for x_square (a plain dot product), so K_ii is exactly 1.
    for (Eigen::Index i = 0; i < l_; ++i) sq_[i] = X_.row(i).squaredNorm();
    const std::size_t colBytes = std::size_t(l_) * sizeof(float);
    full_ = std::size_t(l_) * colBytes <= memoryBytes;
    if (full_) {
      buildFull();
    } else {
      capacity_ = std::max<std::size_t>(2, memoryBytes / std::max<std::size_t>(colBytes, 1));
      slot_.assign(std::size_t(l_), {});
      present_.assign(std::size_t(l_), false);
    }
  }

  Eigen::Index size() const { return l_; }
  bool precomputed() const { return full_; }
  /// Number of columns computed so far (kernel evaluations / l).
  std::size_t columnsComputed() const { return computed_; }

  /// K(:, i) as l floats.
  const float* column(Eigen::Index i) {
    if (full_) return K_.get() + std::size_t(i) * std::size_t(l_);
    if (present_[std::size_t(i)]) {
      lru_.splice(lru_.end(), lru_, slot_[std::size_t(i)]);  // most recently used at the back
      return lru_.back().values.data();
    }
    if (lru_.size() >= capacity_) {
      present_[std::size_t(lru_.front().index)] = false;
      // Reuse the evicted buffer.
      lru_.splice(lru_.end(), lru_, lru_.begin());
    } else {
      lru_.emplace_back();
      lru_.back().values.resize(std::size_t(l_));
    }
    Entry& e = lru_.back();
    e.index = i;
    computeColumn(i, e.values.data());
    slot_[std::size_t(i)] = std::prev(lru_.end());
    present_[std::size_t(i)] = true;
    return e.values.data();
  }

private:
  struct Entry {
    Eigen::Index index = 0;
    std::vector<float> values;
  };

  void buildFull() {
    // Dot products in column blocks (the lower triangle only, each block one product in its own
    // small buffer: no l x l double matrix), exponentials on that triangle, then mirrored.
    // Not zero-filled: every entry is written below, by both threads (first-touch faults too).
    K_.reset(new float[std::size_t(l_) * std::size_t(l_)]);
    const std::size_t L = std::size_t(l_);
    const Eigen::Index block = 64;
    const Eigen::Index nb = (l_ + block - 1) / block;
    parallel_for<Eigen::Index>(0, nb, [&](Eigen::Index b) {
      const Eigen::Index j0 = b * block, w = std::min(block, l_ - j0), h = l_ - j0;
      const Eigen::MatrixXd G = X_.middleRows(j0, h) * X_.middleRows(j0, w).transpose();  // h x w
      for (Eigen::Index jj = 0; jj < w; ++jj) {
        const Eigen::Index j = j0 + jj;
        float* col = K_.get() + std::size_t(j) * L;
        col[j] = 1.0f;
        for (Eigen::Index i = j + 1; i < l_; ++i)
          col[i] = float(std::exp(-gamma_ * (sq_[i] + sq_[j] - 2 * G(i - j0, jj))));
      }
    });
    // Mirror: column i's rows above the diagonal from the lower triangle (exactly symmetric, as
    // LIBSVM's Q); each column is written by one thread.
    float* K = K_.get();
    parallel_for<std::size_t>(1, L, [&](std::size_t i) {
      for (std::size_t j = 0; j < i; ++j) K[i * L + j] = K[j * L + i];
    });
    computed_ = std::size_t(l_);
  }

  void computeColumn(Eigen::Index j, float* out) {
    const Eigen::VectorXd dots = X_ * X_.row(j).transpose();
    for (Eigen::Index i = 0; i < l_; ++i)
      out[i] = i == j ? 1.0f : float(std::exp(-gamma_ * (sq_[i] + sq_[j] - 2 * dots[i])));
    ++computed_;
  }

  const RowMatrix& X_;
  double gamma_;
  Eigen::Index l_;
  Eigen::VectorXd sq_;
  bool full_ = false;
  std::unique_ptr<float[]> K_;  // full mode: l x l, column-major
  std::size_t capacity_ = 0, computed_ = 0;
  std::list<Entry> lru_;
  std::vector<std::list<Entry>::iterator> slot_;
  std::vector<bool> present_;
};

}  // namespace morphage
