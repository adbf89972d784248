/// \file segmented_model.hpp
/// SegmentedModel: one PCA model per facial segment (eyes, nose, mouth, rest, or any user set;
/// thesis section 3.2, after Blanz and Vetter), blended across segment borders so that a face
/// combined from independent segment coefficients shows no seams.
///
/// Blending: each segment's hard indicator is diffused over the mesh graph (repeated averaging
/// over the 1-ring, `blendIterations` times), which gives smooth weights w_s(v) that sum to one at
/// every vertex. Segment s's PCA is trained on all vertices where w_s > supportThreshold (its
/// region plus a margin), and an instance is v(x) = sum_s w_s(x) r_s(x), r_s the segment's
/// reconstruction. The transition is about sqrt(blendIterations) edges wide on each side of a
/// border; it should be at least the scale over which the training shapes vary smoothly.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/random.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// Options of SegmentedModel::build.
struct SegmentedModelOptions {
  int blendIterations = 30;         ///< diffusion steps of the segment weights (border ~ sqrt of this in edges)
  double supportThreshold = 1e-3;   ///< vertices with w_s above this belong to segment s's model
  PCABuildOptions pca;              ///< options for every segment's PCA
};

template <class Scalar_>
class SegmentedModel {
public:
  using Scalar = Scalar_;
  using Index = Eigen::Index;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Weights = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;  ///< #V x #segments

  SegmentedModel() = default;

  /// Builds from m samples (rows, each 3 * #V coordinates stacked as eq. 2.11), the mesh
  /// triangles (#F x 3 vertex indices, shared by all samples) and one segment label per vertex
  /// (values 0 .. S-1, every label used at least once).
  template <class DX, class DF>
  static SegmentedModel build(const Eigen::MatrixBase<DX>& samples, const Eigen::MatrixBase<DF>& triangles,
                              const std::vector<int>& labels, const SegmentedModelOptions& opt = {}) {
    const Index nv = Index(labels.size());
    if (nv == 0) throw InvalidArgument("SegmentedModel::build: no vertex labels");
    if (samples.cols() != 3 * nv)
      throw InvalidArgument("SegmentedModel::build: samples have " + std::to_string(samples.cols()) +
                            " columns, expected 3 * " + std::to_string(nv) + " (one label per vertex)");
    if (triangles.cols() != 3) throw InvalidArgument("SegmentedModel::build: triangles must be #F x 3");
    if (opt.blendIterations < 0) throw InvalidArgument("SegmentedModel::build: blendIterations must be >= 0");
    int S = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] < 0)
        throw InvalidArgument("SegmentedModel::build: vertex " + std::to_string(i) + " has negative label " +
                              std::to_string(labels[i]));
      S = std::max(S, labels[i] + 1);
    }
    std::vector<int> count(std::size_t(S), 0);
    for (int l : labels) ++count[std::size_t(l)];
    for (int s = 0; s < S; ++s)
      if (count[std::size_t(s)] == 0)
        throw InvalidArgument("SegmentedModel::build: segment label " + std::to_string(s) + " has no vertices");

    SegmentedModel sm;
    sm.labels_ = labels;
    // 1-ring adjacency (with duplicates removed).
    std::vector<std::vector<Index>> nbr(static_cast<std::size_t>(nv));
    for (Index f = 0; f < triangles.rows(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const Index a = Index(triangles(f, k)), b = Index(triangles(f, (k + 1) % 3));
        if (a < 0 || a >= nv || b < 0 || b >= nv)
          throw InvalidArgument("SegmentedModel::build: triangle " + std::to_string(f) + " references a vertex outside [0, " +
                                std::to_string(nv) + ")");
        nbr[std::size_t(a)].push_back(b);
        nbr[std::size_t(b)].push_back(a);
      }
    }
    for (auto& n : nbr) {
      std::sort(n.begin(), n.end());
      n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    // Diffused weights: W <- (W + sum of neighbours) / (1 + degree), a stochastic averaging, so
    // the columns keep summing to one per vertex.
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nv, S);
    for (Index v = 0; v < nv; ++v) W(v, labels[std::size_t(v)]) = 1.0;
    for (int it = 0; it < opt.blendIterations; ++it) {
      Eigen::MatrixXd N = W;
      for (Index v = 0; v < nv; ++v) {
        for (Index u : nbr[std::size_t(v)]) N.row(v) += W.row(u);
        N.row(v) /= double(1 + nbr[std::size_t(v)].size());
      }
      W.swap(N);
    }
    // Threshold the supports and renormalise.
    for (Index v = 0; v < nv; ++v) {
      for (int s = 0; s < S; ++s)
        if (W(v, s) <= opt.supportThreshold && s != labels[std::size_t(v)]) W(v, s) = 0;
      W.row(v) /= W.row(v).sum();
    }
    sm.weights_ = W.cast<Scalar>();
    sm.support_.resize(std::size_t(S));
    sm.models_.resize(std::size_t(S));
    for (int s = 0; s < S; ++s) {
      std::vector<Index>& sup = sm.support_[std::size_t(s)];
      for (Index v = 0; v < nv; ++v)
        if (W(v, s) > 0) sup.push_back(v);
      RowMatrix Xs(samples.rows(), Index(sup.size()) * 3);
      for (std::size_t j = 0; j < sup.size(); ++j)
        Xs.middleCols(Index(j) * 3, 3) = samples.middleCols(sup[j] * 3, 3).template cast<Scalar>();
      sm.models_[std::size_t(s)] = PCAModel<Scalar>::buildInPlace(Xs, opt.pca);
    }
    return sm;
  }

  int numSegments() const noexcept { return int(models_.size()); }
  Index numVertices() const noexcept { return Index(labels_.size()); }
  /// Total number of coefficients (sum over segments).
  Index numComponents() const {
    Index k = 0;
    for (const auto& m : models_) k += m.numComponents();
    return k;
  }
  /// Segment s's model over its support vertices (supportVertices(s), 3 coordinates each).
  const PCAModel<Scalar>& segment(int s) const { return models_.at(std::size_t(s)); }
  const std::vector<Index>& supportVertices(int s) const { return support_.at(std::size_t(s)); }
  /// #V x S blend weights (rows sum to one).
  const Weights& weights() const noexcept { return weights_; }
  const std::vector<int>& labels() const noexcept { return labels_; }
  /// Offset of segment s's coefficients in the concatenated vector.
  Index offset(int s) const {
    Index o = 0;
    for (int i = 0; i < s; ++i) o += models_[std::size_t(i)].numComponents();
    return o;
  }

  /// Concatenated coefficients of a full vector (3 * #V): each segment projects its support.
  template <class D>
  Vector coefficients(const Eigen::MatrixBase<D>& v) const {
    checkVector(v.size(), "coefficients");
    Vector a(numComponents());
    for (int s = 0; s < numSegments(); ++s) {
      const auto& sup = support_[std::size_t(s)];
      Vector part(Index(sup.size()) * 3);
      for (std::size_t j = 0; j < sup.size(); ++j) part.segment(Index(j) * 3, 3) = v.segment(sup[j] * 3, 3).template cast<Scalar>();
      a.segment(offset(s), models_[std::size_t(s)].numComponents()) = models_[std::size_t(s)].coefficients(part);
    }
    return a;
  }

  /// Blended instance (3 * #V) of concatenated coefficients.
  template <class D>
  Vector instance(const Eigen::MatrixBase<D>& alpha) const { return combine(alpha, true); }

  /// The unblended combination (each vertex from its own label's model only), for comparison:
  /// this one has seams.
  template <class D>
  Vector hardInstance(const Eigen::MatrixBase<D>& alpha) const { return combine(alpha, false); }

  /// Mean of the blended model (instance of zero coefficients).
  Vector mean() const { return instance(Vector::Zero(numComponents())); }

  /// Random instance with every segment's coefficients ~ N(0, I).
  Vector sample(Random& rng) const {
    Vector a(numComponents());
    for (Index i = 0; i < a.size(); ++i) a(i) = Scalar(rng.normal());
    return instance(a);
  }

private:
  void checkVector(Index n, const char* what) const {
    if (n != 3 * numVertices())
      throw InvalidArgument(std::string("SegmentedModel::") + what + ": vector has " + std::to_string(n) +
                            " entries, expected " + std::to_string(3 * numVertices()));
  }

  template <class D>
  Vector combine(const Eigen::MatrixBase<D>& alpha, bool blend) const {
    if (alpha.size() != numComponents())
      throw InvalidArgument("SegmentedModel::instance: " + std::to_string(alpha.size()) + " coefficients, expected " +
                            std::to_string(numComponents()));
    Vector out = Vector::Zero(3 * numVertices());
    for (int s = 0; s < numSegments(); ++s) {
      const auto& m = models_[std::size_t(s)];
      const Vector r = m.instance(alpha.segment(offset(s), m.numComponents()));
      const auto& sup = support_[std::size_t(s)];
      for (std::size_t j = 0; j < sup.size(); ++j) {
        const Index v = sup[j];
        const Scalar w = blend ? weights_(v, s) : Scalar(labels_[std::size_t(v)] == s ? 1 : 0);
        out.segment(v * 3, 3) += w * r.segment(Index(j) * 3, 3);
      }
    }
    return out;
  }

  std::vector<int> labels_;
  Weights weights_;
  std::vector<std::vector<Index>> support_;
  std::vector<PCAModel<Scalar>> models_;
};

}  // namespace morphage
