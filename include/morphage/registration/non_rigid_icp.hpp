/// \file non_rigid_icp.hpp
/// Non-rigid ICP registration of a template mesh onto a scan (thesis 2.2.3, Algorithm 1), in the
/// optimal-step formulation of Amberg, Romdhani and Vetter (CVPR 2007): every template vertex i
/// carries an affine transform X_i (4 x 3, acting on [v_i; 1]); for a decreasing sequence of
/// stiffness values alpha the energy
///
///   E(X) = sum_i w_i |X_i^T v^_i - u_i|^2 + sum_{(i,j) in edges} (alpha s_ij)^2 |G (X_i - X_j)|_F^2
///        + beta^2 sum_l |X_{k_l}^T v^_{k_l} - p_l|^2 + sum_line lambda |X_k^T v^_k - c_k|^2
///
/// is minimised repeatedly (G = diag(1, 1, 1, gamma)): u_i is the closest *compatible* target
/// point of the current vertex (exact point-to-triangle projection; normals within an angle;
/// never on the target's boundary), w_i a robust (Cauchy) weight of its distance times the
/// user's per-vertex data weight, s_ij the mean per-vertex stiffness factor of the edge's ends,
/// p_l the point landmarks, whose weight beta fades linearly to zero over the levels, and c_k the
/// closest point of a line landmark's curve or surface. Each level iterates until the median
/// vertex change drops below a threshold.
///
/// Performance: the normal matrix (4n x 4n) has the fixed pattern of the mesh graph with 4 x 4
/// blocks, so its ordering, elimination tree and supernodes are computed once
/// (BlockSparseCholesky::analyzePattern); each step only refactorises (in float by default, with
/// iterative refinement in double) and solves the three coordinates as one 3-column solve.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/linalg/preconditioned_cg.hpp"
#include "morphage/geometry/adjacency.hpp"
#include "morphage/geometry/closest_point.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/geometry/point_triangle.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/linalg/block_sparse_cholesky.hpp"
#include "morphage/registration/rigid_alignment.hpp"
#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

/// A template vertex that should land on a given target point (in target units).
struct PointLandmark {
  std::int64_t vertex = 0;            ///< template vertex index
  Eigen::Vector3d target{0, 0, 0};    ///< where it should go
  double weight = 1.0;                ///< relative weight among landmarks
};

/// Template vertices constrained to a user curve (polyline through `points`, `triangles` empty)
/// or surface (triangle mesh `points`/`triangles`, e.g. an outline extruded from a camera view).
/// Each constrained vertex is pulled to its closest point on the curve or surface; the weight
/// does not fade.
struct LineLandmark {
  std::vector<std::int64_t> vertices;                              ///< template vertex indices
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points; ///< #P by 3 (target units)
  TriangleMatrix triangles;                                        ///< empty: polyline; else surface
  bool closed = false;                                             ///< polyline: join last to first
  double weight = 1.0;                                             ///< lambda (relative to data weights)
};

/// Options of NonRigidICP. Distances are relative to the template's bounding-box diagonal, which
/// makes the defaults independent of the data's units.
struct NonRigidICPOptions {
  std::vector<double> stiffness{50, 20, 5, 2, 0.8, 0.5, 0.35, 0.2};  ///< alpha per level, decreasing
  double gamma = 1.0;                 ///< weight of the translation part in the stiffness (G)
  double landmarkWeight = 10.0;       ///< beta at the first level; fades linearly to 0 at the last
  int maxIterationsPerLevel = 30;     ///< safety net: inner iterations per level at most (a level that hits it is reported as not converged)
  int andersonDepth = 5;              ///< Anderson acceleration of the inner iterations: previous steps mixed (0 = plain ICP steps)
  /// The stiffness and landmark weights are meant for a template of this many vertices and are
  /// scaled by sqrt(#V / referenceVertices): the data term sums over all vertices while the edge
  /// term of a smooth deformation does not grow with the resolution, so the same schedule gives
  /// the same smoothness (and the same result) for a coarse and a fine template of one shape.
  double referenceVertices = 2000;
  /// Folding guard: after a step, triangles whose normal turned by 90 degrees or more from the
  /// template as first placed (a fold: a smooth deformation does not do that) have their vertices
  /// and 1-ring stiffened 4x and the step is solved again, up to this many times per iteration
  /// (0 = off). The stiffening stays for the rest of the registration and is reported.
  int flipRepairs = 8;
  double medianChangeTolerance = 2e-4;///< stop a level when the median vertex change < this (x the diagonal of the template as aligned onto the target)
  double normalAngleDegrees = 60.0;   ///< compatible: angle between template and target normal below this
  bool rejectBoundary = true;         ///< compatible: not on a boundary edge/vertex of the target mesh
  double maxDistance = std::numeric_limits<double>::infinity();  ///< compatible: closer than this (x the aligned template's diagonal)
  double robustScale = 3.0;           ///< Cauchy weight scale = robustScale x median match distance
  int compatibleCandidates = 16;      ///< nearest triangles/points tried when the closest is incompatible
  bool initialSimilarityFromLandmarks = true;  ///< with >= 3 landmarks, start from their Umeyama similarity
  std::vector<double> vertexStiffness;  ///< optional per-vertex stiffness factor (#V, >= 0)
  std::vector<double> vertexDataWeight; ///< optional per-vertex data weight (#V, >= 0; 0 = no data term)
  bool factorizeInFloat = true;       ///< float factor as preconditioner of CG in double (about 2.5x faster)
  int refinementSteps = 8;            ///< float factorisation: at most this many preconditioned CG steps in double
  /// A level whose last iteration matched fewer than this fraction of the template's vertices
  /// (with data weight) has not registered anything: it is reported as not converged, whatever
  /// its vertex changes say (a template pulled by nothing does not move, and "converges").
  double minMatchedFraction = 0.25;
};

/// What one stiffness level did.
struct NonRigidICPLevelReport {
  double stiffness = 0;        ///< alpha
  double landmarkWeight = 0;   ///< beta used at this level
  int iterations = 0;          ///< inner iterations run
  int factorizations = 0;      ///< numeric factorisations (later iterations reuse the level's factor when they can)
  int accelerationRejected = 0;///< Anderson steps that raised the energy and were replaced by the plain step
  int flipRepairs = 0;         ///< steps solved again with locally stiffened folds
  int flippedTriangles = 0;    ///< triangles folded (normal turned >= 90 degrees from the placed template) after the level
  double medianChange = 0;     ///< median vertex change of the last iteration (template units)
  double meanDistance = 0;     ///< mean distance of the matched vertices to their matches (template units)
  double matchedFraction = 0;  ///< fraction of vertices with a compatible match
  bool converged = false;      ///< the median change fell below the tolerance
  double searchSeconds = 0, assemblySeconds = 0, factorSeconds = 0, solveSeconds = 0;
};

/// What the whole registration did.
struct NonRigidICPReport {
  std::vector<NonRigidICPLevelReport> levels;
  int iterations = 0;           ///< inner iterations over all levels
  double meanDistance = 0;      ///< of the final level
  bool converged = false;       ///< every level converged
  double analyzeSeconds = 0;    ///< one-time pattern analysis
  int flippedTriangles = 0;     ///< folded triangles of the result (normal turned >= 90 degrees from the placed template)
  int stiffenedVertices = 0;    ///< vertices whose stiffness the folding guard raised
  int flippedNormalParts = 0;   ///< point-cloud target: parts of its estimated normals turned to agree with the placed template
  double seconds = 0;           ///< total wall time
};

/// The registered template: vertices in template topology (#V by 3) and the report.
template <class S>
struct NonRigidICPResult {
  PointMatrix<S> vertices;
  NonRigidICPReport report;
};

namespace detail {
/// Anderson acceleration (type II) of a fixed-point iteration X -> G(X) on matrices: the next
/// iterate is G minus the combination of the last `depth` changes of G that best cancels the
/// current residual G - X (least squares by column-pivoted QR).
class AndersonHistory {
public:
  explicit AndersonHistory(int depth) : depth_(depth) {}
  void clear() {
    dG_.clear();
    dF_.clear();
    have_ = false;
  }
  /// X: the current iterate, G: its image under the map. Returns the next iterate and says
  /// whether it is extrapolated (otherwise it is G itself).
  Eigen::MatrixXd next(const Eigen::MatrixXd& X, const Eigen::MatrixXd& G, bool& accelerated) {
    accelerated = false;
    if (depth_ <= 0) return G;
    const Eigen::MatrixXd F = G - X;
    if (have_) {
      dG_.push_back(G - prevG_);
      dF_.push_back(F - prevF_);
      if (int(dG_.size()) > depth_) {
        dG_.pop_front();
        dF_.pop_front();
      }
    }
    prevG_ = G;
    prevF_ = F;
    have_ = true;
    const Eigen::Index m = Eigen::Index(dF_.size()), len = F.size();
    if (m == 0) return G;
    Eigen::MatrixXd D(len, m);
    for (Eigen::Index j = 0; j < m; ++j) D.col(j) = Eigen::Map<const Eigen::VectorXd>(dF_[std::size_t(j)].data(), len);
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(D);
    const Eigen::VectorXd theta = qr.solve(Eigen::Map<const Eigen::VectorXd>(F.data(), len));
    if (!theta.allFinite()) return G;
    Eigen::MatrixXd Xn = G;
    for (Eigen::Index j = 0; j < m; ++j) Xn.noalias() -= theta(j) * dG_[std::size_t(j)];
    accelerated = true;
    return Xn;
  }

private:
  int depth_;
  std::deque<Eigen::MatrixXd> dG_, dF_;
  Eigen::MatrixXd prevG_, prevF_;
  bool have_ = false;
};
}  // namespace detail

/// Non-rigid ICP of a template mesh (any adapted Mesh) onto target meshes or point clouds.
/// Construct once per template (the pattern analysis is reused for every target).
template <class Mesh>
class NonRigidICP {
public:
  using Scalar = mesh_scalar_t<Mesh>;

  /// Copies the template's vertices and faces and analyses the sparsity pattern.
  explicit NonRigidICP(const Mesh& templ, NonRigidICPOptions options = {}) : options_(std::move(options)) {
    check_mesh<Mesh>();
    V0_ = validatedVertices(templ, "NonRigidICP template").template cast<double>();
    F_ = validatedFaces(templ, std::size_t(V0_.rows()), "NonRigidICP template");
    if (V0_.rows() < 3) throw InvalidArgument("NonRigidICP: the template needs at least 3 vertices");
    if (F_.rows() == 0) throw InvalidArgument("NonRigidICP: the template needs triangles (its edges regularise the deformation)");
    validateOptions();
    // Normalised frame: centred at the centroid, unit bounding-box diagonal.
    center_ = V0_.colwise().mean().transpose();
    const Eigen::Vector3d lo = V0_.colwise().minCoeff().transpose(), hi = V0_.colwise().maxCoeff().transpose();
    diagonal_ = (hi - lo).norm();
    if (!(diagonal_ > 0)) throw InvalidArgument("NonRigidICP: the template's vertices all coincide");
    Vn_ = (V0_.rowwise() - center_.transpose()) / diagonal_;
    const MeshEdges E = meshEdges(F_);
    edges_.reserve(std::size_t(E.numEdges()));
    for (Eigen::Index e = 0; e < E.numEdges(); ++e) edges_.emplace_back(E.edges(e, 0), E.edges(e, 1));
    const auto t0 = std::chrono::steady_clock::now();
    if (options_.factorizeInFloat) cholF_.analyzePattern(int(V0_.rows()), edges_);
    else {
      cholD_.analyzePattern(int(V0_.rows()), edges_);
      doubleAnalyzed_ = true;
    }
    analyzeSeconds_ = seconds(t0);
  }

  const NonRigidICPOptions& options() const noexcept { return options_; }
  std::size_t numVertices() const noexcept { return std::size_t(V0_.rows()); }

  /// Point landmarks (template vertex -> target point); replaces earlier ones.
  /// Throws InvalidArgument for a vertex given twice (one vertex cannot reach two targets) and,
  /// when the start is their similarity (>= 3 landmarks), for landmarks that are (nearly)
  /// collinear on the template or on the target: a similarity is not determined by them.
  void setLandmarks(std::vector<PointLandmark> landmarks) {
    std::vector<std::int64_t> seen;
    for (const auto& l : landmarks) seen.push_back(l.vertex);
    std::sort(seen.begin(), seen.end());
    for (std::size_t i = 1; i < seen.size(); ++i)
      if (seen[i] == seen[i - 1])
        throw InvalidArgument("NonRigidICP landmarks: vertex " + std::to_string(seen[i]) + " is given twice");
    for (const auto& l : landmarks) {
      if (l.vertex < 0 || l.vertex >= V0_.rows())
        throw InvalidArgument("NonRigidICP landmark: vertex " + std::to_string(l.vertex) + " outside 0.." +
                              std::to_string(V0_.rows() - 1));
      if (!l.target.allFinite() || !std::isfinite(l.weight) || l.weight < 0)
        throw InvalidArgument("NonRigidICP landmark at vertex " + std::to_string(l.vertex) + ": non-finite target or bad weight");
    }
    if (options_.initialSimilarityFromLandmarks && landmarks.size() >= 3) {
      PointMatrix<double> a(Eigen::Index(landmarks.size()), 3), b(Eigen::Index(landmarks.size()), 3);
      for (std::size_t l = 0; l < landmarks.size(); ++l) {
        a.row(Eigen::Index(l)) = V0_.row(Eigen::Index(landmarks[l].vertex)).template cast<double>();
        b.row(Eigen::Index(l)) = landmarks[l].target.transpose();
      }
      requireSpread(a, "template vertices");
      requireSpread(b, "target points");
    }
    landmarks_ = std::move(landmarks);
  }
  /// Adds a line (curve or surface) landmark.
  void addLineLandmark(LineLandmark line) {
    if (line.points.rows() < (line.triangles.rows() ? 3 : 1))
      throw InvalidArgument("NonRigidICP line landmark: too few points (" + std::to_string(line.points.rows()) + ")");
    morphage::requireFinite(line.points, "NonRigidICP line landmark points");
    for (auto v : line.vertices)
      if (v < 0 || v >= V0_.rows())
        throw InvalidArgument("NonRigidICP line landmark: vertex " + std::to_string(v) + " outside 0.." + std::to_string(V0_.rows() - 1));
    Line l;
    l.vertices = line.vertices;
    l.weight = line.weight;
    l.closed = line.closed;
    l.points = (line.points.rowwise() - center_.transpose()) / diagonal_;
    if (line.triangles.rows() > 0) l.surface = std::make_shared<ClosestPointQuery<double>>(l.points, line.triangles);
    lines_.push_back(std::move(l));
  }

  /// Registers onto a target mesh (any adapted type; zero faces = point cloud).
  template <class TargetMesh>
  NonRigidICPResult<Scalar> compute(const TargetMesh& target, const ProgressCallback& progress = {}) {
    const auto V = validatedVertices(target, "NonRigidICP target");
    const auto F = validatedFaces(target, std::size_t(V.rows()), "NonRigidICP target");
    // A point cloud that comes with its normals (TriangleMesh read from a PLY/OBJ with them) is
    // matched with those, not with estimated ones.
    if constexpr (std::is_same<TargetMesh, TriangleMesh<mesh_scalar_t<TargetMesh>>>::value)
      if (F.rows() == 0 && target.hasNormals())
        return compute(PointMatrix<double>(V.template cast<double>()), F,
                       PointMatrix<double>(target.normals.template cast<double>()), progress);
    return compute(PointMatrix<double>(V.template cast<double>()), F, PointMatrix<double>(), progress);
  }

  /// Registers onto a target given as arrays (#V by 3 vertices; #F by 3 faces or empty for a cloud).
  NonRigidICPResult<Scalar> compute(const PointMatrix<double>& targetV, const TriangleMatrix& targetF,
                                    const ProgressCallback& progress = {}) {
    return compute(targetV, targetF, PointMatrix<double>(), progress);
  }

  /// As above, with the target's own vertex normals (#V by 3, used for point clouds; empty:
  /// estimated by estimatePointCloudNormals).
  NonRigidICPResult<Scalar> compute(const PointMatrix<double>& targetV, const TriangleMatrix& targetF,
                                    const PointMatrix<double>& targetNormals, const ProgressCallback& progress = {}) {
    const auto tStart = std::chrono::steady_clock::now();
    morphage::requireFinite(targetV, "NonRigidICP target vertices");
    if (targetV.rows() < 3) throw InvalidArgument("NonRigidICP: the target has " + std::to_string(targetV.rows()) + " points, need at least 3");
    {
      const Eigen::RowVector3d lo = targetV.colwise().minCoeff(), hi = targetV.colwise().maxCoeff();
      if (!((hi - lo).norm() > 1e-9 * diagonal_))
        throw InvalidArgument("NonRigidICP: all target points coincide (bounding box diagonal " +
                              std::to_string((hi - lo).norm()) + "): nothing to register onto");
    }
    const PointMatrix<double> Tn = (targetV.rowwise() - center_.transpose()) / diagonal_;
    ClosestPointQuery<double> query(Tn, targetF, targetNormals);
    const Eigen::Index n = V0_.rows();
    // Homogeneous template coordinates v^_i = [v_i; 1] in the normalised frame.
    Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> Vh(n, 4);
    Vh.leftCols<3>() = Vn_;
    Vh.col(3).setOnes();
    // Start: identity transforms, or the landmarks' similarity.
    Eigen::MatrixXd X(4 * n, 3);
    Eigen::Matrix<double, 4, 3> X0 = Eigen::Matrix<double, 4, 3>::Zero();
    X0.topRows<3>().setIdentity();
    // Tolerances are relative to the size of the template as aligned onto the target, so a template
    // given in other units than its target (mm vs m) converges exactly as one in the same units.
    double alignedScale = 1.0;
    if (options_.initialSimilarityFromLandmarks && landmarks_.size() >= 3) {
      PointMatrix<double> a(Eigen::Index(landmarks_.size()), 3), b(Eigen::Index(landmarks_.size()), 3);
      for (std::size_t l = 0; l < landmarks_.size(); ++l) {
        a.row(Eigen::Index(l)) = Vn_.row(Eigen::Index(landmarks_[l].vertex));
        b.row(Eigen::Index(l)) = ((landmarks_[l].target - center_) / diagonal_).transpose();
      }
      const SimilarityTransform<double> T = umeyamaTransform<double>(a, b, true);
      alignedScale = T.scale;
      X0.topRows<3>() = (T.scale * T.rotation).transpose();
      X0.row(3) = T.translation.transpose();
    }
    for (Eigen::Index i = 0; i < n; ++i) X.middleRows<4>(4 * i) = X0;
    // A cloud without normals: the estimated normals' sign per connected part is a guess, so it
    // is taken from the template as placed by the landmarks (an open patch would otherwise be
    // flipped whole and every correspondence rejected as incompatible).
    int flippedParts = 0;
    const PointMatrix<double> placed = positions(Vh, X);
    if (targetF.rows() == 0 && targetNormals.rows() == 0)
      flippedParts = query.orientEstimatedNormals(placed, vertexNormals(placed, F_, NormalWeighting::Area));
    const PointMatrix<double> placedFaceNormals = faceNormals(placed, F_);
    flipBoost_.assign(std::size_t(n), 1.0);

    NonRigidICPResult<Scalar> result;
    NonRigidICPReport& rep = result.report;
    rep.analyzeSeconds = analyzeSeconds_;
    rep.flippedNormalParts = flippedParts;
    const std::size_t levels = options_.stiffness.size();
    const std::size_t totalSteps = levels * std::size_t(options_.maxIterationsPerLevel);
    std::size_t step = 0;
    const double minCos = std::cos(options_.normalAngleDegrees * kPi / 180.0);
    const double maxDist = options_.maxDistance * alignedScale;  // relative to the aligned template's diagonal
    PointMatrix<double> P = positions(Vh, X);
    std::vector<ClosestPoint<double>> match(static_cast<std::size_t>(n));
    std::vector<double> w(static_cast<std::size_t>(n));
    rep.converged = true;
    const double resolution = std::sqrt(double(n) / options_.referenceVertices);
    for (std::size_t level = 0; level < levels; ++level) {
      NonRigidICPLevelReport lr;
      lr.stiffness = options_.stiffness[level];
      lr.landmarkWeight = levels > 1 ? options_.landmarkWeight * (1.0 - double(level) / double(levels - 1)) : options_.landmarkWeight;
      const double alpha = lr.stiffness * resolution, beta = lr.landmarkWeight * resolution;
      // Anderson acceleration of the fixed-point map X -> (one ICP step from X), safeguarded by
      // the energy: an accelerated point whose energy exceeds the last accepted one is replaced
      // by the plain step it was extrapolated from, and the history restarts. Point-to-point
      // ICP creeps along the surface in many small steps; mixing the last few removes most.
      detail::AndersonHistory anderson(options_.andersonDepth);
      Eigen::MatrixXd plainStep;        // G(X_prev): the safe fallback of an accelerated X
      bool accelerated = false;
      double acceptedEnergy = std::numeric_limits<double>::infinity();
      double sigma = 0;                 // robust scale, fixed per level so energies compare
      auto matchAndWeigh = [&](const PointMatrix<double>& Pc, bool newSigma) {
        const PointMatrix<double> N = vertexNormals(Pc, F_, NormalWeighting::Area);
        parallel_for<Eigen::Index>(0, n, [&](Eigen::Index i) {
          if (dataWeight(i) > 0)
            match[std::size_t(i)] = query.closestCompatible(Pc.row(i).transpose(), N.row(i).transpose(), minCos,
                                                            options_.rejectBoundary, maxDist, options_.compatibleCandidates);
          else
            match[std::size_t(i)] = ClosestPoint<double>{};
        }, Eigen::Index(128));
        std::vector<double> dist;
        dist.reserve(std::size_t(n));
        for (Eigen::Index i = 0; i < n; ++i)
          if (match[std::size_t(i)].valid()) dist.push_back(std::sqrt(match[std::size_t(i)].squaredDistance));
        if (newSigma) sigma = std::max(options_.robustScale * median(dist), 1e-6 * alignedScale);
        double sumDist = 0;
        for (Eigen::Index i = 0; i < n; ++i) {
          const ClosestPoint<double>& c = match[std::size_t(i)];
          if (!c.valid()) {
            w[std::size_t(i)] = 0;
            continue;
          }
          const double d = std::sqrt(c.squaredDistance);
          sumDist += d;
          w[std::size_t(i)] = dataWeight(i) / (1.0 + (d / sigma) * (d / sigma));
        }
        lr.matchedFraction = double(dist.size()) / double(n);
        lr.meanDistance = dist.empty() ? 0.0 : sumDist / double(dist.size()) * diagonal_;
      };
      for (int it = 0; it < options_.maxIterationsPerLevel; ++it, ++step) {
        reportProgress(progress, "stiffness " + formatNumber(lr.stiffness), step, totalSteps);
        // 1. closest compatible points and robust weights for the current surface
        auto t0 = std::chrono::steady_clock::now();
        matchAndWeigh(P, it == 0);
        double energy = this->energy(Vh, X, P, match, w, alpha, beta, sigma);
        if (accelerated && !(energy <= acceptedEnergy)) {
          X = plainStep;
          P = positions(Vh, X);
          matchAndWeigh(P, false);
          energy = this->energy(Vh, X, P, match, w, alpha, beta, sigma);
          anderson.clear();
          ++lr.accelerationRejected;
        }
        acceptedEnergy = energy;
        lr.searchSeconds += seconds(t0);
        // 2. the regularised step
        t0 = std::chrono::steady_clock::now();
        assemble(Vh, X, match, w, alpha, beta, P);
        lr.assemblySeconds += seconds(t0);
        Eigen::MatrixXd G = solveSystem(lr, it > 0, X);
        PointMatrix<double> PG = positions(Vh, G);
        for (int repair = 0; repair < options_.flipRepairs; ++repair) {
          const std::vector<Eigen::Index> folded = foldedFaces(PG, placedFaceNormals);
          if (folded.empty()) break;
          stiffenAround(folded);
          ++lr.flipRepairs;
          t0 = std::chrono::steady_clock::now();
          assemble(Vh, X, match, w, alpha, beta, P);
          lr.assemblySeconds += seconds(t0);
          G = solveSystem(lr, false, X);
          PG = positions(Vh, G);
          anderson.clear();  // the energy changed with the stiffness
          acceptedEnergy = std::numeric_limits<double>::infinity();
        }
        std::vector<double> change(static_cast<std::size_t>(n));
        for (Eigen::Index i = 0; i < n; ++i) change[std::size_t(i)] = (PG.row(i) - P.row(i)).norm();
        lr.medianChange = median(change) * diagonal_;
        lr.iterations = it + 1;
        // 3. the thesis's stopping rule: the plain step moved the median vertex less than the tolerance
        if (median(change) < options_.medianChangeTolerance * alignedScale) {
          X = G;
          P = PG;
          lr.converged = lr.matchedFraction >= options_.minMatchedFraction;
          step += std::size_t(options_.maxIterationsPerLevel - it - 1);
          break;
        }
        plainStep = G;
        X = anderson.next(X, G, accelerated);
        P = accelerated ? positions(Vh, X) : PG;
        if (it + 1 == options_.maxIterationsPerLevel && accelerated) {  // the cap: keep the verified plain step
          X = G;
          P = PG;
        }
      }
      if (lr.matchedFraction < options_.minMatchedFraction) lr.converged = false;
      lr.flippedTriangles = int(foldedFaces(P, placedFaceNormals).size());
      rep.iterations += lr.iterations;
      rep.converged = rep.converged && lr.converged;
      rep.levels.push_back(lr);
    }
    reportProgress(progress, "done", totalSteps, totalSteps);
    // Final mean distance of the result to the target.
    {
      std::vector<double> d(static_cast<std::size_t>(n));
      parallel_for<Eigen::Index>(0, n, [&](Eigen::Index i) { d[std::size_t(i)] = std::sqrt(query.closest(P.row(i).transpose()).squaredDistance); },
                                 Eigen::Index(256));
      double s = 0;
      for (double x : d) s += x;
      rep.meanDistance = s / double(n) * diagonal_;
    }
    rep.flippedTriangles = rep.levels.empty() ? 0 : rep.levels.back().flippedTriangles;
    rep.stiffenedVertices = int(std::count_if(flipBoost_.begin(), flipBoost_.end(), [](double b) { return b > 1.0; }));
    result.vertices = ((P * diagonal_).rowwise() + center_.transpose()).template cast<Scalar>();
    rep.seconds = seconds(tStart);
    return result;
  }

  /// Registers and writes the result into `out` (same topology as the template).
  template <class TargetMesh, class OutMesh>
  NonRigidICPReport apply(const TargetMesh& target, OutMesh& out, const ProgressCallback& progress = {}) {
    check_mutable_mesh<OutMesh>();
    if (mesh_traits<OutMesh>::num_vertices(out) != numVertices())
      throw InvalidArgument("NonRigidICP::apply: output mesh has " + std::to_string(mesh_traits<OutMesh>::num_vertices(out)) +
                            " vertices, the template " + std::to_string(numVertices()));
    NonRigidICPResult<Scalar> r = compute(target, progress);
    for (Eigen::Index i = 0; i < r.vertices.rows(); ++i)
      mesh_traits<OutMesh>::set_vertex(out, std::size_t(i), r.vertices.row(i).transpose().template cast<mesh_scalar_t<OutMesh>>());
    return r.report;
  }

private:
  struct Line {
    std::vector<std::int64_t> vertices;
    PointMatrix<double> points;
    std::shared_ptr<ClosestPointQuery<double>> surface;
    bool closed = false;
    double weight = 1;
  };

  static double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  static std::string formatNumber(double v) {
    std::string s = std::to_string(v);
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }
  static double median(std::vector<double> v) {
    if (v.empty()) return 0;
    const std::size_t m = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(m), v.end());
    return v[m];
  }

  // Landmark points must span a plane: the second singular value of the centred points is at
  // least 1e-3 of the first (otherwise the similarity's rotation is undetermined).
  static void requireSpread(const PointMatrix<double>& P, const char* what) {
    const Eigen::RowVector3d c = P.colwise().mean();
    const Eigen::MatrixXd D = P.rowwise() - c;
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(D).singularValues();
    if (!(sv(0) > 0) || sv(1) < 1e-3 * sv(0))
      throw InvalidArgument(std::string("NonRigidICP landmarks: the ") + what + " are " +
                            (sv(0) > 0 ? "(nearly) collinear" : "all at one point") +
                            ": at least three landmarks must span a plane to determine the start similarity");
  }

  void validateOptions() const {
    const auto& o = options_;
    if (o.stiffness.empty()) throw InvalidArgument("NonRigidICP: the stiffness schedule is empty");
    for (std::size_t k = 0; k < o.stiffness.size(); ++k)
      if (!(o.stiffness[k] > 0) || !std::isfinite(o.stiffness[k]))
        throw InvalidArgument("NonRigidICP: stiffness " + std::to_string(k) + " is " + std::to_string(o.stiffness[k]) +
                              ", expected a positive number");
    for (std::size_t k = 1; k < o.stiffness.size(); ++k)
      if (o.stiffness[k] > o.stiffness[k - 1])
        throw InvalidArgument("NonRigidICP: the stiffness schedule must not increase (Algorithm 1 relaxes it), but level " +
                              std::to_string(k) + " has " + std::to_string(o.stiffness[k]) + " after " +
                              std::to_string(o.stiffness[k - 1]));
    if (!(o.minMatchedFraction >= 0 && o.minMatchedFraction <= 1))
      throw InvalidArgument("NonRigidICP: minMatchedFraction must be in [0, 1]");
    if (o.maxIterationsPerLevel < 1) throw InvalidArgument("NonRigidICP: maxIterationsPerLevel must be >= 1");
    if (o.andersonDepth < 0) throw InvalidArgument("NonRigidICP: andersonDepth must be >= 0 (0 = plain steps)");
    if (o.flipRepairs < 0) throw InvalidArgument("NonRigidICP: flipRepairs must be >= 0 (0 = no folding guard)");
    if (!(o.referenceVertices > 0) || !std::isfinite(o.referenceVertices))
      throw InvalidArgument("NonRigidICP: referenceVertices must be a positive number, got " + std::to_string(o.referenceVertices));
    if (!(o.medianChangeTolerance > 0) || !std::isfinite(o.medianChangeTolerance))
      throw InvalidArgument("NonRigidICP: medianChangeTolerance must be positive, got " + std::to_string(o.medianChangeTolerance));
    if (!(o.gamma > 0)) throw InvalidArgument("NonRigidICP: gamma must be positive");
    if (!(o.landmarkWeight >= 0)) throw InvalidArgument("NonRigidICP: landmarkWeight must be >= 0");
    if (!(o.robustScale > 0)) throw InvalidArgument("NonRigidICP: robustScale must be positive");
    if (!o.vertexStiffness.empty() && o.vertexStiffness.size() != std::size_t(V0_.rows()))
      throw InvalidArgument("NonRigidICP: " + std::to_string(o.vertexStiffness.size()) + " per-vertex stiffness factors for " +
                            std::to_string(V0_.rows()) + " vertices");
    if (!o.vertexDataWeight.empty() && o.vertexDataWeight.size() != std::size_t(V0_.rows()))
      throw InvalidArgument("NonRigidICP: " + std::to_string(o.vertexDataWeight.size()) + " per-vertex data weights for " +
                            std::to_string(V0_.rows()) + " vertices");
    for (double v : o.vertexStiffness)
      if (!(v >= 0) || !std::isfinite(v)) throw InvalidArgument("NonRigidICP: per-vertex stiffness factors must be finite and >= 0");
    for (double v : o.vertexDataWeight)
      if (!(v >= 0) || !std::isfinite(v)) throw InvalidArgument("NonRigidICP: per-vertex data weights must be finite and >= 0");
  }

  double dataWeight(Eigen::Index i) const {
    return options_.vertexDataWeight.empty() ? 1.0 : options_.vertexDataWeight[std::size_t(i)];
  }
  double stiffnessFactor(Eigen::Index i) const {
    const double boost = flipBoost_.empty() ? 1.0 : flipBoost_[std::size_t(i)];
    return boost * (options_.vertexStiffness.empty() ? 1.0 : options_.vertexStiffness[std::size_t(i)]);
  }

  /// Faces whose normal at P points against (or across, dot <= 0) their normal in the placed template.
  std::vector<Eigen::Index> foldedFaces(const PointMatrix<double>& P, const PointMatrix<double>& reference) const {
    std::vector<Eigen::Index> out;
    for (Eigen::Index f = 0; f < F_.rows(); ++f) {
      const Eigen::Vector3d a = P.row(F_(f, 0)).transpose(), b = P.row(F_(f, 1)).transpose(), c = P.row(F_(f, 2)).transpose();
      const Eigen::Vector3d r = reference.row(f).transpose();
      if (r.squaredNorm() > 0 && (b - a).cross(c - a).dot(r) <= 0) out.push_back(f);
    }
    return out;
  }

  /// Raises the stiffness 4x at the vertices of the given faces and their 1-ring.
  void stiffenAround(const std::vector<Eigen::Index>& faces) {
    if (ring_.empty()) {
      ring_.resize(std::size_t(V0_.rows()));
      for (const auto& e : edges_) {
        ring_[std::size_t(e.first)].push_back(e.second);
        ring_[std::size_t(e.second)].push_back(e.first);
      }
    }
    std::vector<char> mark(std::size_t(V0_.rows()), 0);
    for (Eigen::Index f : faces)
      for (int k = 0; k < 3; ++k) {
        const int v = F_(f, k);
        mark[std::size_t(v)] = 1;
        for (int u : ring_[std::size_t(v)]) mark[std::size_t(u)] = 1;
      }
    for (std::size_t v = 0; v < mark.size(); ++v)
      if (mark[v]) flipBoost_[v] *= 4.0;
  }

  static PointMatrix<double> positions(const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& Vh, const Eigen::MatrixXd& X) {
    PointMatrix<double> P(Vh.rows(), 3);
    for (Eigen::Index i = 0; i < Vh.rows(); ++i) P.row(i) = Vh.row(i) * X.middleRows<4>(4 * i);
    return P;
  }

  /// Closest point on a line landmark to p (normalised frame).
  static Eigen::Vector3d closestOnLine(const Line& l, const Eigen::Vector3d& p) {
    if (l.surface) return l.surface->closest(p).point;
    if (l.points.rows() == 1) return l.points.row(0).transpose();
    Eigen::Vector3d best = l.points.row(0).transpose();
    double bestD = std::numeric_limits<double>::infinity();
    const Eigen::Index segs = l.closed ? l.points.rows() : l.points.rows() - 1;
    for (Eigen::Index s = 0; s < segs; ++s) {
      const Eigen::Vector3d a = l.points.row(s).transpose(), b = l.points.row((s + 1) % l.points.rows()).transpose();
      const double t = closestParamOnSegment<double>(p, a, b);
      const Eigen::Vector3d q = a + t * (b - a);
      const double d = (q - p).squaredNorm();
      if (d < bestD) {
        bestD = d;
        best = q;
      }
    }
    return best;
  }

  /// The objective the step minimises, at transforms X with surface P: the robust (Cauchy) data
  /// term sum w_i sigma^2 log(1 + d_i^2 / sigma^2) whose reweighted least squares the step is,
  /// the stiffness over the edges, the point and line landmarks.
  double energy(const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& Vh, const Eigen::MatrixXd& X,
                const PointMatrix<double>& P, const std::vector<ClosestPoint<double>>& match, const std::vector<double>& w,
                double alpha, double beta, double sigma) const {
    double e = 0;
    for (Eigen::Index i = 0; i < Vh.rows(); ++i)
      if (w[std::size_t(i)] > 0)
        e += dataWeight(i) * sigma * sigma * std::log1p(match[std::size_t(i)].squaredDistance / (sigma * sigma));
    const Eigen::Vector4d g2(1, 1, 1, options_.gamma * options_.gamma);
    for (const auto& edge : edges_) {
      const int i = edge.first, j = edge.second;
      const double st = alpha * 0.5 * (stiffnessFactor(i) + stiffnessFactor(j));
      const Eigen::Matrix<double, 4, 3> d = X.middleRows<4>(4 * i) - X.middleRows<4>(4 * j);
      e += st * st * (g2.asDiagonal() * d.cwiseAbs2()).sum();
    }
    for (const auto& l : landmarks_) {
      const Eigen::Index i = Eigen::Index(l.vertex);
      e += beta * beta * l.weight * (P.row(i).transpose() - (l.target - center_) / diagonal_).squaredNorm();
    }
    for (const auto& l : lines_)
      for (auto vi : l.vertices) e += l.weight * (P.row(Eigen::Index(vi)).transpose() - closestOnLine(l, P.row(Eigen::Index(vi)).transpose())).squaredNorm();
    return e;
  }

  void assemble(const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& Vh, const Eigen::MatrixXd& X,
                const std::vector<ClosestPoint<double>>& match, const std::vector<double>& w, double alpha, double beta,
                const PointMatrix<double>& P) {
    const Eigen::Index n = Vh.rows();
    using B4 = Eigen::Matrix4d;
    A_.diagonal.assign(std::size_t(n), B4::Zero());
    A_.offDiagonal.resize(edges_.size());
    A_.edges = edges_;
    rhs_.setZero(4 * n, 3);
    Eigen::Vector4d g2(1, 1, 1, options_.gamma * options_.gamma);
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const int i = edges_[e].first, j = edges_[e].second;
      const double s = alpha * 0.5 * (stiffnessFactor(i) + stiffnessFactor(j));
      const Eigen::Vector4d d = s * s * g2;
      A_.diagonal[std::size_t(i)].diagonal() += d;
      A_.diagonal[std::size_t(j)].diagonal() += d;
      A_.offDiagonal[e] = -B4(d.asDiagonal());
    }
    // Damping toward the current transforms keeps data-free components well posed; tiny.
    const double damping = 1e-8;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector4d v = Vh.row(i).transpose();
      B4& D = A_.diagonal[std::size_t(i)];
      D.diagonal().array() += damping;
      rhs_.middleRows<4>(4 * i) += damping * X.middleRows<4>(4 * i);
      const double wi = w[std::size_t(i)];
      if (wi > 0) {
        D.noalias() += wi * v * v.transpose();
        rhs_.middleRows<4>(4 * i).noalias() += wi * v * match[std::size_t(i)].point.transpose();
      }
    }
    if (beta > 0)
      for (const auto& l : landmarks_) {
        const Eigen::Index i = Eigen::Index(l.vertex);
        const Eigen::Vector4d v = Vh.row(i).transpose();
        const double b = beta * beta * l.weight;
        A_.diagonal[std::size_t(i)].noalias() += b * v * v.transpose();
        rhs_.middleRows<4>(4 * i).noalias() += b * v * ((l.target - center_) / diagonal_).transpose();
      }
    for (const auto& l : lines_)
      for (auto vi : l.vertices) {
        const Eigen::Index i = Eigen::Index(vi);
        const Eigen::Vector4d v = Vh.row(i).transpose();
        const Eigen::Vector3d c = closestOnLine(l, P.row(i).transpose());
        A_.diagonal[std::size_t(i)].noalias() += l.weight * v * v.transpose();
        rhs_.middleRows<4>(4 * i).noalias() += l.weight * v * c.transpose();
      }
  }

  // `reuse`: the matrix differs from the factorised one only by the data weights of one more
  // iteration at the same stiffness, so the old float factor still preconditions CG well; warm
  // started from the current transforms `Xcur`, a few steps reach the tolerance and the costly
  // refactorisation is skipped. Falls through to a fresh factor when CG does not get there.
  Eigen::MatrixXd solveSystem(NonRigidICPLevelReport& lr, bool reuse, const Eigen::MatrixXd& Xcur) {
    auto t0 = std::chrono::steady_clock::now();
    Eigen::MatrixXd X;
    if (options_.factorizeInFloat && !useDouble_ && reuse && floatFactorValid_) {
      auto floatSolve = [&](const Eigen::MatrixXd& R) -> Eigen::MatrixXd {
        return cholF_.solve(R.cast<float>()).template cast<double>();
      };
      X = Xcur;
      const PCGReport cg = preconditionedConjugateGradient([&](const Eigen::MatrixXd& P) { return A_.multiply(P); },
                                                           floatSolve, rhs_, X, 2 * options_.refinementSteps, 1e-7);
      lr.solveSeconds += seconds(t0);
      if (cg.relativeResidual < 1e-6) return X;
      t0 = std::chrono::steady_clock::now();
    }
    if (options_.factorizeInFloat && !useDouble_) {
      Af_.diagonal.resize(A_.diagonal.size());
      Af_.offDiagonal.resize(A_.offDiagonal.size());
      for (std::size_t i = 0; i < A_.diagonal.size(); ++i) Af_.diagonal[i] = A_.diagonal[i].template cast<float>();
      for (std::size_t e = 0; e < A_.offDiagonal.size(); ++e) Af_.offDiagonal[e] = A_.offDiagonal[e].template cast<float>();
      const bool ok = cholF_.factorize(Af_);
      floatFactorValid_ = ok;
      ++lr.factorizations;
      lr.factorSeconds += seconds(t0);
      t0 = std::chrono::steady_clock::now();
      if (ok) {
        // Preconditioned conjugate gradients on the double system, preconditioned by the float
        // factor (column-wise, the three coordinates together): converges in a few steps where
        // plain iterative refinement stalls on stiff levels.
        auto floatSolve = [&](const Eigen::MatrixXd& R) -> Eigen::MatrixXd {
          return cholF_.solve(R.cast<float>()).template cast<double>();
        };
        X = floatSolve(rhs_);
        const PCGReport cg = preconditionedConjugateGradient([&](const Eigen::MatrixXd& P) { return A_.multiply(P); },
                                                             floatSolve, rhs_, X, options_.refinementSteps, 1e-7);
        const double rel = cg.relativeResidual;
        lr.solveSeconds += seconds(t0);
        if (rel < 1e-6) return X;
      }
      // float was not accurate enough for this system: use double from now on
      useDouble_ = true;
      t0 = std::chrono::steady_clock::now();
    }
    if (!doubleAnalyzed_) {
      cholD_.analyzePattern(int(V0_.rows()), edges_);
      doubleAnalyzed_ = true;
    }
    ++lr.factorizations;
    if (!cholD_.factorize(A_)) throw NumericalError("NonRigidICP: the normal matrix is not positive definite (no data on a component?)");
    lr.factorSeconds += seconds(t0);
    t0 = std::chrono::steady_clock::now();
    X = cholD_.solve(rhs_);
    lr.solveSeconds += seconds(t0);
    return X;
  }

  NonRigidICPOptions options_;
  PointMatrix<double> V0_, Vn_;
  TriangleMatrix F_;
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
  double diagonal_ = 1;
  std::vector<std::pair<int, int>> edges_;
  std::vector<std::vector<int>> ring_;  // 1-ring of each vertex (built on the first fold)
  std::vector<double> flipBoost_;       // per-vertex stiffness raised by the folding guard
  std::vector<PointLandmark> landmarks_;
  std::vector<Line> lines_;
  BlockSparseCholesky<float, 4> cholF_;
  BlockSparseCholesky<double, 4> cholD_;
  bool doubleAnalyzed_ = false, useDouble_ = false, floatFactorValid_ = false;
  double analyzeSeconds_ = 0;
  BlockSymmetricMatrix<double, 4> A_;
  BlockSymmetricMatrix<float, 4> Af_;
  Eigen::MatrixXd rhs_;
};

}  // namespace morphage
