/// \file block_sparse_cholesky.hpp
/// Supernodal multifrontal Cholesky factorisation for symmetric positive definite matrices made
/// of dense B x B blocks over a graph (one block row/column per graph node), such as the normal
/// matrix of non-rigid ICP (B = 4: one 4 x 3 affine per vertex, couplings along mesh edges).
///
/// Why not Eigen::SimplicialLLT: for a 53,490-vertex mesh the 213,960 x 213,960 NICP matrix takes
/// about 11 s per factorisation there (a column-at-a-time code runs at ~3 GFlop/s). The pattern
/// is the mesh graph with 4 x 4 blocks, so the fill is computed once on the graph (AMD ordering,
/// elimination tree, supernodes) and the numeric work is done on dense fronts with Eigen's
/// blocked kernels (LLT, TRSM, SYRK), which is several times faster. `analyzePattern` once,
/// `factorize` per step, `solve` with any number of right-hand sides.
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "morphage/config.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"

namespace morphage {

/// A symmetric matrix of n x n blocks, each B x B: the n diagonal blocks plus one off-diagonal
/// block per graph edge (i, j), i != j, stored as the block at (row j, column i) for the edge
/// as given, i.e. block(j, i) = offDiagonal[e] and block(i, j) = offDiagonal[e]^T.
template <class Scalar, int B>
struct BlockSymmetricMatrix {
  using Block = Eigen::Matrix<Scalar, B, B>;
  std::vector<Block, Eigen::aligned_allocator<Block>> diagonal;     ///< n blocks (symmetric)
  std::vector<Block, Eigen::aligned_allocator<Block>> offDiagonal;  ///< one per edge
  std::vector<std::pair<int, int>> edges;                           ///< (i, j) per off-diagonal block

  int numNodes() const noexcept { return int(diagonal.size()); }

  /// y = A x for x, y of n*B rows (node-major: row i*B + c), any number of columns.
  template <class DerivedX>
  Eigen::Matrix<Scalar, Eigen::Dynamic, DerivedX::ColsAtCompileTime> multiply(const Eigen::MatrixBase<DerivedX>& x) const {
    Eigen::Matrix<Scalar, Eigen::Dynamic, DerivedX::ColsAtCompileTime> y(x.rows(), x.cols());
    for (int i = 0; i < numNodes(); ++i) y.template middleRows<B>(i * B).noalias() = diagonal[std::size_t(i)] * x.template middleRows<B>(i * B);
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const int i = edges[e].first, j = edges[e].second;
      y.template middleRows<B>(j * B).noalias() += offDiagonal[e] * x.template middleRows<B>(i * B);
      y.template middleRows<B>(i * B).noalias() += offDiagonal[e].transpose() * x.template middleRows<B>(j * B);
    }
    return y;
  }

  /// The same matrix as an Eigen sparse matrix (both triangles), for baselines and tests.
  Eigen::SparseMatrix<Scalar> toSparse() const {
    std::vector<Eigen::Triplet<Scalar>> t;
    t.reserve(diagonal.size() * B * B + edges.size() * 2 * B * B);
    for (int i = 0; i < numNodes(); ++i)
      for (int r = 0; r < B; ++r)
        for (int c = 0; c < B; ++c) t.emplace_back(i * B + r, i * B + c, diagonal[std::size_t(i)](r, c));
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const int i = edges[e].first, j = edges[e].second;
      for (int r = 0; r < B; ++r)
        for (int c = 0; c < B; ++c) {
          t.emplace_back(j * B + r, i * B + c, offDiagonal[e](r, c));
          t.emplace_back(i * B + c, j * B + r, offDiagonal[e](r, c));
        }
    }
    Eigen::SparseMatrix<Scalar> S(numNodes() * B, numNodes() * B);
    S.setFromTriplets(t.begin(), t.end());
    return S;
  }
};

/// Supernodal multifrontal LL^T of a BlockSymmetricMatrix with a fixed graph.
template <class Scalar, int B>
class BlockSparseCholesky {
public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using BlockMatrix = BlockSymmetricMatrix<Scalar, B>;

  /// Computes the fill-reducing ordering (AMD on the node graph), the elimination tree, the
  /// supernodes and every front's row structure. `edges` as in BlockSymmetricMatrix; duplicate
  /// edges are allowed (their blocks add up).
  void analyzePattern(int numNodes, const std::vector<std::pair<int, int>>& edges) {
    if (numNodes <= 0) throw InvalidArgument("BlockSparseCholesky: the graph has no nodes");
    n_ = numNodes;
    edges_ = edges;
    for (const auto& e : edges)
      if (e.first < 0 || e.second < 0 || e.first >= n_ || e.second >= n_ || e.first == e.second)
        throw InvalidArgument("BlockSparseCholesky: edge (" + std::to_string(e.first) + ", " + std::to_string(e.second) +
                              ") is not a pair of distinct nodes in [0, " + std::to_string(n_) + ")");
    // 1. AMD ordering of the node graph.
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(edges.size() * 2 + std::size_t(n_));
    for (int i = 0; i < n_; ++i) t.emplace_back(i, i, 1.0);
    for (const auto& e : edges) {
      t.emplace_back(e.first, e.second, 1.0);
      t.emplace_back(e.second, e.first, 1.0);
    }
    Eigen::SparseMatrix<double> G(n_, n_);
    G.setFromTriplets(t.begin(), t.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;
    Eigen::AMDOrdering<int> ordering;
    ordering(G, amd);  // amd.indices()[new] = old
    std::vector<int> newOf(static_cast<std::size_t>(n_)), oldOf(static_cast<std::size_t>(n_));
    for (int k = 0; k < n_; ++k) oldOf[std::size_t(k)] = amd.indices()[k];
    for (int k = 0; k < n_; ++k) newOf[std::size_t(oldOf[std::size_t(k)])] = k;

    // 2. Adjacency (upper part: neighbours with a larger new index) and elimination tree.
    std::vector<std::vector<int>> lower(static_cast<std::size_t>(n_));  // for column j: rows i > j
    for (const auto& e : edges) {
      int a = newOf[std::size_t(e.first)], b = newOf[std::size_t(e.second)];
      if (a > b) std::swap(a, b);
      lower[std::size_t(a)].push_back(b);
    }
    std::vector<int> parent = eliminationTree(lower);
    // 3. Postorder, so supernodes are contiguous and fronts form a stack.
    std::vector<int> post = postorder(parent);
    std::vector<int> rank(static_cast<std::size_t>(n_));
    for (int k = 0; k < n_; ++k) rank[std::size_t(post[std::size_t(k)])] = k;
    perm_.assign(std::size_t(n_), 0);  // perm_[old] = final position
    for (int o = 0; o < n_; ++o) perm_[std::size_t(o)] = rank[std::size_t(newOf[std::size_t(o)])];
    std::vector<std::vector<int>> lowerP(static_cast<std::size_t>(n_));
    for (const auto& e : edges) {
      int a = perm_[std::size_t(e.first)], b = perm_[std::size_t(e.second)];
      if (a > b) std::swap(a, b);
      lowerP[std::size_t(a)].push_back(b);
    }
    for (auto& l : lowerP) {
      std::sort(l.begin(), l.end());
      l.erase(std::unique(l.begin(), l.end()), l.end());
    }
    parent = eliminationTree(lowerP);

    // 4. Column structures (rows below the diagonal) by merging children, then supernodes.
    std::vector<std::vector<int>> childrenOf(static_cast<std::size_t>(n_));
    for (int j = 0; j < n_; ++j)
      if (parent[std::size_t(j)] >= 0) childrenOf[std::size_t(parent[std::size_t(j)])].push_back(j);
    std::vector<std::vector<int>> colStruct(static_cast<std::size_t>(n_));
    std::vector<int> mark(std::size_t(n_), -1);
    for (int j = 0; j < n_; ++j) {
      std::vector<int>& s = colStruct[std::size_t(j)];
      mark[std::size_t(j)] = j;
      for (int i : lowerP[std::size_t(j)])
        if (mark[std::size_t(i)] != j) {
          mark[std::size_t(i)] = j;
          s.push_back(i);
        }
      for (int c : childrenOf[std::size_t(j)]) {
        for (int i : colStruct[std::size_t(c)])
          if (i != j && mark[std::size_t(i)] != j) {
            mark[std::size_t(i)] = j;
            s.push_back(i);
          }
      }
      std::sort(s.begin(), s.end());
    }
    // Supernode boundaries: j+1 joins j's supernode when j's only structure beyond j+1 is
    // j+1's structure (parent(j) = j+1 and the counts match). Small supernodes are also merged
    // when few explicit zeros result (relaxed amalgamation), for faster dense kernels.
    superStart_.clear();
    superStart_.push_back(0);
    for (int j = 0; j + 1 < n_; ++j) {
      const bool chain = parent[std::size_t(j)] == j + 1 &&
                         colStruct[std::size_t(j)].size() == colStruct[std::size_t(j + 1)].size() + 1;
      const int width = j + 1 - superStart_.back();
      if (!(chain && width < maxSupernodeWidth_)) superStart_.push_back(j + 1);
    }
    superStart_.push_back(n_);
    const int ns = int(superStart_.size()) - 1;
    superOf_.assign(std::size_t(n_), 0);
    for (int s = 0; s < ns; ++s)
      for (int j = superStart_[std::size_t(s)]; j < superStart_[std::size_t(s + 1)]; ++j) superOf_[std::size_t(j)] = s;
    // Front rows per supernode (in node units): its columns, then the structure of its last column.
    frontRows_.assign(std::size_t(ns), {});
    superParent_.assign(std::size_t(ns), -1);
    superChildren_.assign(std::size_t(ns), {});
    panelOffset_.assign(std::size_t(ns) + 1, 0);
    for (int s = 0; s < ns; ++s) {
      const int c0 = superStart_[std::size_t(s)], c1 = superStart_[std::size_t(s + 1)];
      std::vector<int>& rows = frontRows_[std::size_t(s)];
      for (int j = c0; j < c1; ++j) rows.push_back(j);
      for (int i : colStruct[std::size_t(c1 - 1)]) rows.push_back(i);
      const int p = parent[std::size_t(c1 - 1)];
      if (p >= 0) {
        superParent_[std::size_t(s)] = superOf_[std::size_t(p)];
        superChildren_[std::size_t(superOf_[std::size_t(p)])].push_back(s);
      }
      const std::size_t m = rows.size() * B, w = std::size_t(c1 - c0) * B;
      panelOffset_[std::size_t(s) + 1] = panelOffset_[std::size_t(s)] + m * w;
    }
    // Where each input block lands: for diagonal block of old node o -> (supernode, local row/col);
    // for each edge -> the lower-triangle block position.
    diagPos_.assign(std::size_t(n_), {});
    for (int o = 0; o < n_; ++o) {
      const int j = perm_[std::size_t(o)];
      const int s = superOf_[std::size_t(j)];
      diagPos_[std::size_t(o)] = {s, j - superStart_[std::size_t(s)], j - superStart_[std::size_t(s)]};
    }
    edgePos_.assign(edges.size(), {});
    edgeTransposed_.assign(edges.size(), 0);
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const int a = perm_[std::size_t(edges[e].first)], b = perm_[std::size_t(edges[e].second)];
      const int col = std::min(a, b), row = std::max(a, b);
      const int s = superOf_[std::size_t(col)];
      const std::vector<int>& rows = frontRows_[std::size_t(s)];
      const int local = int(std::lower_bound(rows.begin(), rows.end(), row) - rows.begin());
      MORPHAGE_ASSERT(local < int(rows.size()) && rows[std::size_t(local)] == row);
      edgePos_[e] = {s, local, col - superStart_[std::size_t(s)]};
      // stored block is (row = second, col = first); transposed when first maps below second
      edgeTransposed_[e] = a > b ? 1 : 0;
    }
    panel_.assign(panelOffset_.back(), Scalar(0));
    subtrees_.clear();
    top_.clear();
    splitTree();
    analyzed_ = true;
    factorized_ = false;
  }

  /// Numeric factorisation; the matrix must have the analysed graph (same edges, same order).
  /// Returns false (and info() = NumericalIssue) when the matrix is not positive definite.
  bool factorize(const BlockMatrix& A) {
    if (!analyzed_) throw InvalidArgument("BlockSparseCholesky::factorize: call analyzePattern first");
    if (A.numNodes() != n_ || A.offDiagonal.size() != edges_.size())
      throw InvalidArgument("BlockSparseCholesky::factorize: matrix has " + std::to_string(A.numNodes()) + " nodes and " +
                            std::to_string(A.offDiagonal.size()) + " edge blocks, the analysed pattern " +
                            std::to_string(n_) + " and " + std::to_string(edges_.size()));
    std::fill(panel_.begin(), panel_.end(), Scalar(0));
    // Scatter the input into the panels (lower triangle of each front's leading columns).
    for (int o = 0; o < n_; ++o) {
      const Pos& p = diagPos_[std::size_t(o)];
      auto P = panelMap(p.super);
      P.template block<B, B>(p.row * B, p.col * B) += A.diagonal[std::size_t(o)];
    }
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const Pos& p = edgePos_[e];
      auto P = panelMap(p.super);
      if (edgeTransposed_[e]) P.template block<B, B>(p.row * B, p.col * B) += A.offDiagonal[e].transpose();
      else P.template block<B, B>(p.row * B, p.col * B) += A.offDiagonal[e];
    }
    const int ns = int(superStart_.size()) - 1;
    std::vector<Matrix> updates(static_cast<std::size_t>(ns));  // update matrix of each finished child
    // Disjoint subtrees of the supernode tree are independent: they run in parallel, each in
    // postorder on one thread, then the supernodes above them run in order. Each supernode does
    // the same arithmetic whichever thread runs it, so the factor does not depend on threads.
    const auto& subtrees = subtrees_;
    const auto& top = top_;
    std::vector<char> failed(subtrees.size() + 1, 0);
    parallel_for(std::size_t(0), subtrees.size(), [&](std::size_t t) {
      std::vector<int> position(std::size_t(n_), -1);
      for (int sn : subtrees[t])
        if (!factorSupernode(sn, updates, position)) {
          failed[t] = 1;
          return;
        }
    });
    ok_ = std::find(failed.begin(), failed.end(), char(1)) == failed.end();
    if (ok_) {
      std::vector<int> position(std::size_t(n_), -1);
      for (int sn : top)
        if (!factorSupernode(sn, updates, position)) {
          ok_ = false;
          break;
        }
    }
    factorized_ = ok_;
    return ok_;
  }

  /// Solves A X = Rhs for node-major Rhs (n*B rows, any number of columns).
  template <class Derived>
  Matrix solve(const Eigen::MatrixBase<Derived>& rhs) const {
    if (!factorized_) throw InvalidArgument("BlockSparseCholesky::solve: no successful factorisation");
    if (rhs.rows() != Eigen::Index(n_) * B)
      throw InvalidArgument("BlockSparseCholesky::solve: right-hand side has " + std::to_string(rhs.rows()) +
                            " rows, expected " + std::to_string(n_ * B));
    const Eigen::Index k = rhs.cols();
    Matrix x(rhs.rows(), k);
    for (int o = 0; o < n_; ++o) x.template middleRows<B>(Eigen::Index(perm_[std::size_t(o)]) * B) = rhs.template middleRows<B>(Eigen::Index(o) * B).template cast<Scalar>();
    // Forward: the subtrees in parallel (their contributions to top rows summed afterwards, in
    // subtree order), then the top supernodes in order. Backward: the reverse.
    std::vector<Matrix> acc(subtrees_.size());
    parallel_for(std::size_t(0), subtrees_.size(), [&](std::size_t t) {
      Matrix tmp;
      acc[t] = Matrix::Zero(Eigen::Index(numTopNodes_) * B, k);
      for (int sn : subtrees_[t]) forwardSupernode(sn, x, tmp, &acc[t]);
    });
    for (const Matrix& a : acc)
      for (int t : top_)
        for (int node = superStart_[std::size_t(t)]; node < superStart_[std::size_t(t + 1)]; ++node)
          x.middleRows(Eigen::Index(node) * B, B) += a.middleRows(Eigen::Index(topNodeIndex_[std::size_t(node)]) * B, B);
    Matrix tmp;
    for (int sn : top_) forwardSupernode(sn, x, tmp, nullptr);
    for (auto it = top_.rbegin(); it != top_.rend(); ++it) backwardSupernode(*it, x, tmp);
    parallel_for(std::size_t(0), subtrees_.size(), [&](std::size_t t) {
      Matrix tmpT;
      for (auto it = subtrees_[t].rbegin(); it != subtrees_[t].rend(); ++it) backwardSupernode(*it, x, tmpT);
    });
    Matrix out(rhs.rows(), k);
    for (int o = 0; o < n_; ++o) out.template middleRows<B>(Eigen::Index(o) * B) = x.template middleRows<B>(Eigen::Index(perm_[std::size_t(o)]) * B);
    return out;
  }

  /// Eigen::Success after a successful factorize, NumericalIssue otherwise.
  Eigen::ComputationInfo info() const noexcept { return factorized_ ? Eigen::Success : Eigen::NumericalIssue; }
  /// Stored entries of the factor (dense panels), a measure of fill.
  std::size_t factorEntries() const noexcept { return panel_.size(); }
  /// Number of supernodes.
  std::size_t numSupernodes() const noexcept { return superStart_.empty() ? 0 : superStart_.size() - 1; }

private:
  /// Assembles supernode s's front from its panel and its children's update matrices, factors
  /// its leading columns and leaves its own update matrix for the parent. False if not PD.
  bool factorSupernode(int s, std::vector<Matrix>& updates, std::vector<int>& position) {
    const std::vector<int>& rows = frontRows_[std::size_t(s)];
    const int w = (superStart_[std::size_t(s + 1)] - superStart_[std::size_t(s)]);
    const Eigen::Index m = Eigen::Index(rows.size()) * B, wb = Eigen::Index(w) * B;
    Matrix F = Matrix::Zero(m, m);
    F.leftCols(wb) = panelMap(s);
    for (std::size_t r = 0; r < rows.size(); ++r) position[std::size_t(rows[r])] = int(r);
    // extend-add the children's update matrices
    for (int c : superChildren_[std::size_t(s)]) {
      Matrix& U = updates[std::size_t(c)];
      const std::vector<int>& crow = frontRows_[std::size_t(c)];
      const int cw = superStart_[std::size_t(c + 1)] - superStart_[std::size_t(c)];
      const int cu = int(crow.size()) - cw;
      for (int jj = 0; jj < cu; ++jj) {
        const int pj = position[std::size_t(crow[std::size_t(cw + jj)])];
        for (int ii = jj; ii < cu; ++ii) {
          const int pi = position[std::size_t(crow[std::size_t(cw + ii)])];
          F.template block<B, B>(Eigen::Index(pi) * B, Eigen::Index(pj) * B) +=
              U.template block<B, B>(Eigen::Index(ii) * B, Eigen::Index(jj) * B);
        }
      }
      U.resize(0, 0);
    }
    // dense partial factorisation of the front
    Eigen::Ref<Matrix> F11 = F.topLeftCorner(wb, wb);
    Eigen::LLT<Eigen::Ref<Matrix>, Eigen::Lower> llt(F11);
    if (llt.info() != Eigen::Success) return false;
    if (m > wb) {
      auto L11 = F.topLeftCorner(wb, wb).template triangularView<Eigen::Lower>();
      auto L21 = F.bottomLeftCorner(m - wb, wb);
      L11.transpose().template solveInPlace<Eigen::OnTheRight>(L21);
      if (superParent_[std::size_t(s)] >= 0) {
        Matrix& U = updates[std::size_t(s)];
        U = F.bottomRightCorner(m - wb, m - wb);
        U.template selfadjointView<Eigen::Lower>().rankUpdate(L21, Scalar(-1));
      }
    }
    panelMap(s) = F.leftCols(wb);
    return true;
  }

  /// Splits the supernode forest for the parallel factorisation and solves: `subtrees_` (each
  /// in postorder) can run concurrently; `top_` (in postorder) holds the supernodes above them.
  /// The costliest subtree is split at its root until it costs at most 1/8 of the work left
  /// below, or there are 32 subtrees (measured best on 2 cores for the 53k-vertex benchmark). The split does not depend on the thread count, so neither
  /// do the results (the solves sum contributions to `top_` rows per subtree, in a fixed order).
  void splitTree() {
    std::vector<std::vector<int>>& subtrees = subtrees_;
    std::vector<int>& top = top_;
    const int ns = int(superStart_.size()) - 1;
    std::vector<double> cost(std::size_t(ns), 0.0);  // of the whole subtree, children first
    for (int s = 0; s < ns; ++s) {
      const double m = double(frontRows_[std::size_t(s)].size()), w = double(superStart_[std::size_t(s + 1)] - superStart_[std::size_t(s)]);
      cost[std::size_t(s)] += w * m * m;  // dense work of the front, up to a constant
      if (superParent_[std::size_t(s)] >= 0) cost[std::size_t(superParent_[std::size_t(s)])] += cost[std::size_t(s)];
    }
    const int threads = 4;  // split granularity, not the thread count (see above)
    std::vector<int> roots;
    for (int s = 0; s < ns; ++s)
      if (superParent_[std::size_t(s)] < 0) roots.push_back(s);
    {
      auto costlier = [&](int a, int b) { return cost[std::size_t(a)] < cost[std::size_t(b)]; };
      std::make_heap(roots.begin(), roots.end(), costlier);
      double total = 0;
      for (int r : roots) total += cost[std::size_t(r)];
      while (!roots.empty() && int(roots.size()) < 8 * threads) {
        const int r = roots.front();
        if (cost[std::size_t(r)] <= total / (2.0 * threads) || superChildren_[std::size_t(r)].empty()) break;
        std::pop_heap(roots.begin(), roots.end(), costlier);
        roots.pop_back();
        top.push_back(r);
        total -= cost[std::size_t(r)];
        for (int c : superChildren_[std::size_t(r)]) {
          roots.push_back(c);
          std::push_heap(roots.begin(), roots.end(), costlier);
          total += cost[std::size_t(c)];
        }
      }
    }
    std::sort(top.begin(), top.end());
    std::sort(roots.begin(), roots.end(), [&](int a, int b) { return cost[std::size_t(a)] > cost[std::size_t(b)]; });
    for (int r : roots) {
      std::vector<int> members, stack{r};
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        members.push_back(v);
        for (int c : superChildren_[std::size_t(v)]) stack.push_back(c);
      }
      std::sort(members.begin(), members.end());  // children precede parents
      subtrees.push_back(std::move(members));
    }
    // Compact row index of every node that belongs to a top supernode.
    topNodeIndex_.assign(std::size_t(n_), -1);
    numTopNodes_ = 0;
    for (int t : top)
      for (int c = superStart_[std::size_t(t)]; c < superStart_[std::size_t(t + 1)]; ++c) topNodeIndex_[std::size_t(c)] = numTopNodes_++;
  }

  /// Forward substitution L y = b on supernode s; contributions to rows of top supernodes go to
  /// `topAcc` when given (a parallel subtree), all others straight into x.
  void forwardSupernode(int s, Matrix& x, Matrix& tmp, Matrix* topAcc) const {
    const auto P = panelMapConst(s);
    const std::vector<int>& rows = frontRows_[std::size_t(s)];
    const Eigen::Index wb = P.cols(), m = P.rows();
    const Eigen::Index c0 = Eigen::Index(superStart_[std::size_t(s)]) * B;
    P.topLeftCorner(wb, wb).template triangularView<Eigen::Lower>().solveInPlace(x.middleRows(c0, wb));
    if (m > wb) {
      tmp.noalias() = P.bottomRows(m - wb) * x.middleRows(c0, wb);
      const std::size_t w = std::size_t(wb / B);
      for (std::size_t r = w; r < rows.size(); ++r) {
        const int ti = topAcc ? topNodeIndex_[std::size_t(rows[r])] : -1;
        if (ti >= 0) topAcc->middleRows(Eigen::Index(ti) * B, B) -= tmp.middleRows(Eigen::Index(r - w) * B, B);
        else x.middleRows(Eigen::Index(rows[r]) * B, B) -= tmp.middleRows(Eigen::Index(r - w) * B, B);
      }
    }
  }

  /// Backward substitution L^T x = y on supernode s (reads only rows of its ancestors).
  void backwardSupernode(int s, Matrix& x, Matrix& tmp) const {
    const auto P = panelMapConst(s);
    const std::vector<int>& rows = frontRows_[std::size_t(s)];
    const Eigen::Index wb = P.cols(), m = P.rows();
    const Eigen::Index c0 = Eigen::Index(superStart_[std::size_t(s)]) * B;
    if (m > wb) {
      const std::size_t w = std::size_t(wb / B);
      tmp.resize(m - wb, x.cols());
      for (std::size_t r = w; r < rows.size(); ++r)
        tmp.middleRows(Eigen::Index(r - w) * B, B) = x.middleRows(Eigen::Index(rows[r]) * B, B);
      x.middleRows(c0, wb).noalias() -= P.bottomRows(m - wb).transpose() * tmp;
    }
    P.topLeftCorner(wb, wb).template triangularView<Eigen::Lower>().transpose().solveInPlace(x.middleRows(c0, wb));
  }

  struct Pos {
    int super = 0, row = 0, col = 0;
  };
  using PanelMap = Eigen::Map<Matrix>;
  using ConstPanelMap = Eigen::Map<const Matrix>;

  PanelMap panelMap(int s) {
    const Eigen::Index m = Eigen::Index(frontRows_[std::size_t(s)].size()) * B;
    const Eigen::Index w = Eigen::Index(superStart_[std::size_t(s + 1)] - superStart_[std::size_t(s)]) * B;
    return PanelMap(panel_.data() + panelOffset_[std::size_t(s)], m, w);
  }
  ConstPanelMap panelMapConst(int s) const {
    const Eigen::Index m = Eigen::Index(frontRows_[std::size_t(s)].size()) * B;
    const Eigen::Index w = Eigen::Index(superStart_[std::size_t(s + 1)] - superStart_[std::size_t(s)]) * B;
    return ConstPanelMap(panel_.data() + panelOffset_[std::size_t(s)], m, w);
  }

  /// Liu's elimination tree from the strictly lower pattern given per column (rows > column).
  std::vector<int> eliminationTree(const std::vector<std::vector<int>>& lowerByCol) const {
    // Row-wise access: for row i, the columns j < i with A(i, j) != 0.
    std::vector<std::vector<int>> rowCols(static_cast<std::size_t>(n_));
    for (int j = 0; j < n_; ++j)
      for (int i : lowerByCol[std::size_t(j)]) rowCols[std::size_t(i)].push_back(j);
    std::vector<int> parent(std::size_t(n_), -1), ancestor(std::size_t(n_), -1);
    for (int i = 0; i < n_; ++i) {
      for (int j : rowCols[std::size_t(i)]) {
        int r = j;
        while (ancestor[std::size_t(r)] != -1 && ancestor[std::size_t(r)] != i) {
          const int next = ancestor[std::size_t(r)];
          ancestor[std::size_t(r)] = i;  // path compression
          r = next;
        }
        if (ancestor[std::size_t(r)] == -1) {
          ancestor[std::size_t(r)] = i;
          parent[std::size_t(r)] = i;
        }
      }
    }
    return parent;
  }

  /// Depth-first postorder of a forest given by parent links (children visited in index order).
  std::vector<int> postorder(const std::vector<int>& parent) const {
    std::vector<int> head(std::size_t(n_), -1), next(std::size_t(n_), -1), post;
    post.reserve(std::size_t(n_));
    for (int j = n_ - 1; j >= 0; --j) {
      const int p = parent[std::size_t(j)];
      if (p < 0) continue;
      next[std::size_t(j)] = head[std::size_t(p)];
      head[std::size_t(p)] = j;
    }
    std::vector<int> stack;
    for (int root = 0; root < n_; ++root) {
      if (parent[std::size_t(root)] != -1) continue;
      stack.push_back(root);
      while (!stack.empty()) {
        const int p = stack.back();
        const int c = head[std::size_t(p)];
        if (c == -1) {
          stack.pop_back();
          post.push_back(p);
        } else {
          head[std::size_t(p)] = next[std::size_t(c)];
          stack.push_back(c);
        }
      }
    }
    return post;
  }

  int n_ = 0;
  int maxSupernodeWidth_ = 64;
  bool analyzed_ = false, factorized_ = false, ok_ = false;
  std::vector<std::pair<int, int>> edges_;
  std::vector<int> perm_;            // old node -> position
  std::vector<int> superStart_;      // first column of each supernode (+ sentinel)
  std::vector<int> superOf_;         // supernode of each column
  std::vector<int> superParent_;
  std::vector<std::vector<int>> superChildren_;
  std::vector<std::vector<int>> frontRows_;  // node rows of each front (sorted)
  std::vector<std::size_t> panelOffset_;
  std::vector<Pos> diagPos_, edgePos_;
  std::vector<char> edgeTransposed_;
  std::vector<Scalar> panel_;
  std::vector<std::vector<int>> subtrees_;  // parallel split of the supernode tree (splitTree)
  std::vector<int> top_;
  std::vector<int> topNodeIndex_;           // node -> compact row among top supernodes, or -1
  int numTopNodes_ = 0;
};

}  // namespace morphage
