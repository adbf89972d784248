/// \file segmented_model.hpp
/// SegmentedModel: one PCA model per facial segment (eyes, nose, mouth, rest, or any user set;
/// thesis section 3.2, after Blanz and Vetter), blended across segment borders so that a face
/// combined from independent segment coefficients shows no seams.
///
/// Blending is multiresolution, as Blanz and Vetter blend their segments after Burt and Adelson's
/// image splines: every segment's reconstruction is split into frequency bands on the mesh graph
/// (a Laplacian stack: differences of repeated 1-ring averagings, 0 < c_1 < ... < c_K steps), and
/// band k is blended with segment masks diffused for c_{k+1} steps, the coarse remainder with the
/// widest masks. Fine detail is thus joined over a narrow transition and the low frequencies over
/// a wide one, so no band keeps a step at a seam and fine detail is not washed out over a wide
/// border. Segment s's PCA is trained on all vertices where its widest mask exceeds
/// supportThreshold (its region plus a margin). Outside its support a segment's reconstruction is
/// continued by the unblended face (each vertex from its own segment), so a face that every
/// segment reproduces is reproduced exactly by the blend.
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
  int blendIterations = 32;         ///< diffusion steps of the widest (coarsest band's) masks: its border is ~ sqrt of this in edges
  int blendLevels = 3;              ///< frequency bands; band k of K uses blendIterations / 4^(K-1-k) steps (at least 1), i.e. half the width of the next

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
    if (opt.blendLevels < 1) throw InvalidArgument("SegmentedModel::build: blendLevels must be >= 1, got " + std::to_string(opt.blendLevels));
    sm.adjacency_ = std::move(nbr);
    // Diffusion steps per band, finest first: each band's mask twice as wide as the previous.
    sm.steps_.assign(std::size_t(opt.blendLevels), 0);
    for (int k = 0; k < opt.blendLevels; ++k) {
      double st = double(opt.blendIterations);
      for (int j = k + 1; j < opt.blendLevels; ++j) st /= 4.0;
      sm.steps_[std::size_t(k)] = opt.blendIterations == 0 ? 0 : std::max(1, int(std::lround(st)));
    }
    // Masks: the hard indicators averaged over the 1-ring (W <- (W + sum of neighbours) / (1 +
    // degree), which keeps the rows summing to one) for each band's number of steps.
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nv, S);
    for (Index v = 0; v < nv; ++v) W(v, labels[std::size_t(v)]) = 1.0;
    std::vector<Eigen::MatrixXd> masks;
    int done = 0;
    for (int k = 0; k < opt.blendLevels; ++k) {
      sm.diffuse(W, sm.steps_[std::size_t(k)] - done, static_cast<Eigen::MatrixXd*>(nullptr));
      done = sm.steps_[std::size_t(k)];
      masks.push_back(W);
    }
    // Supports from the widest masks; every band's mask is cut to them and renormalised.
    const Eigen::MatrixXd& widest = masks.back();
    std::vector<std::uint8_t> inSupport(std::size_t(nv) * std::size_t(S), 0);
    for (Index v = 0; v < nv; ++v)
      for (int s = 0; s < S; ++s)
        inSupport[std::size_t(v) * std::size_t(S) + std::size_t(s)] =
            widest(v, s) > opt.supportThreshold || s == labels[std::size_t(v)] ? 1 : 0;
    for (auto& M : masks)
      for (Index v = 0; v < nv; ++v) {
        for (int s = 0; s < S; ++s)
          if (!inSupport[std::size_t(v) * std::size_t(S) + std::size_t(s)]) M(v, s) = 0;
        M.row(v) /= M.row(v).sum();
      }
    sm.bandWeights_.clear();
    for (const auto& M : masks) sm.bandWeights_.push_back(M.cast<Scalar>());
    sm.weights_ = sm.bandWeights_.back();
    W = masks.back();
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
  /// #V x S blend weights of the coarsest band (rows sum to one); they define the supports.
  const Weights& weights() const noexcept { return weights_; }
  /// Number of frequency bands of the blend.
  int numBands() const noexcept { return int(bandWeights_.size()); }
  /// #V x S blend weights of band k (0 = finest detail; the last one also blends the remainder).
  const Weights& bandWeights(int k) const { return bandWeights_.at(std::size_t(k)); }
  /// 1-ring averaging steps that separate band k from band k + 1.
  int bandSteps(int k) const { return steps_.at(std::size_t(k)); }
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

  /// W <- (W + sum of neighbours) / (1 + degree), `steps` times, on the columns of W (#V rows).
  template <class M>
  void diffuse(M& W, int steps, M* scratch) const {
    M local;
    M& N = scratch ? *scratch : local;
    for (int it = 0; it < steps; ++it) {
      N = W;
      for (Index v = 0; v < Index(adjacency_.size()); ++v) {
        for (Index u : adjacency_[std::size_t(v)]) N.row(v) += W.row(u);
        N.row(v) /= typename M::Scalar(1 + adjacency_[std::size_t(v)].size());
      }
      W.swap(N);
    }
  }

  template <class D>
  Vector combine(const Eigen::MatrixBase<D>& alpha, bool blend) const {
    if (alpha.size() != numComponents())
      throw InvalidArgument("SegmentedModel::instance: " + std::to_string(alpha.size()) + " coefficients, expected " +
                            std::to_string(numComponents()));
    const Index nv = numVertices();
    std::vector<Vector> recon(models_.size());
    for (int s = 0; s < numSegments(); ++s) {
      const auto& m = models_[std::size_t(s)];
      recon[std::size_t(s)] = m.instance(alpha.segment(offset(s), m.numComponents()));
    }
    // The unblended face: every vertex from its own segment's reconstruction.
    using Field = Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor>;
    Field hard(nv, 3);
    for (int s = 0; s < numSegments(); ++s) {
      const auto& sup = support_[std::size_t(s)];
      for (std::size_t j = 0; j < sup.size(); ++j)
        if (labels_[std::size_t(sup[j])] == s) hard.row(sup[j]) = recon[std::size_t(s)].segment(Index(j) * 3, 3).transpose();
    }
    if (!blend) return Eigen::Map<const Vector>(hard.data(), 3 * nv);
    // Per segment: its reconstruction continued by the unblended face, split into bands by
    // repeated averaging; band k weighted by the band's masks, the remainder by the widest.
    Field out = Field::Zero(nv, 3), scratch;
    const int K = numBands();
    for (int s = 0; s < numSegments(); ++s) {
      Field f = hard;
      const auto& sup = support_[std::size_t(s)];
      for (std::size_t j = 0; j < sup.size(); ++j) f.row(sup[j]) = recon[std::size_t(s)].segment(Index(j) * 3, 3).transpose();
      int done = 0;
      for (int k = 0; k < K; ++k) {
        Field g = f;
        diffuse(g, steps_[std::size_t(k)] - done, &scratch);
        done = steps_[std::size_t(k)];
        const auto& M = bandWeights_[std::size_t(k)];
        for (Index v : sup) out.row(v) += M(v, s) * (f.row(v) - g.row(v));  // band k = f - blur(f)
        f.swap(g);
      }
      const auto& M = bandWeights_[std::size_t(K - 1)];
      for (Index v : sup) out.row(v) += M(v, s) * f.row(v);  // the coarse remainder
    }
    return Eigen::Map<const Vector>(out.data(), 3 * nv);
  }

  std::vector<int> labels_;
  std::vector<std::vector<Index>> adjacency_;
  std::vector<int> steps_;
  std::vector<Weights> bandWeights_;
  Weights weights_;
  std::vector<std::vector<Index>> support_;
  std::vector<PCAModel<Scalar>> models_;
};

}  // namespace morphage
