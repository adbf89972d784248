// `morphage mesh stack`: meshes in correspondence (same topology, e.g. registered by `morphage
// nicp`) to data vectors, one mesh per row (thesis 2.6, eq. 2.11-2.12): x0 y0 z0 x1 y1 z1 ...,
// optionally aligned by generalized Procrustes first, with the vertex colours as a second matrix.
// The rows feed `morphage pca build --samples`.
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/registration/generalized_procrustes.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace {

struct StackArgs {
  std::vector<std::string> meshes;
  std::string align = "none", out, outColors;
  bool scale = false, quiet = false;
};

void runStack(const StackArgs& a) {
  if (a.meshes.size() < 1) throw morphage_cli::OptionError("mesh stack: give at least one mesh with --meshes");
  if (a.align != "none" && a.align != "procrustes")
    throw morphage_cli::OptionError("mesh stack: --align must be none or procrustes, got '" + a.align + "'");
  if (a.align == "procrustes" && a.meshes.size() < 2)
    throw morphage_cli::OptionError("mesh stack: --align procrustes needs at least 2 meshes");
  morphage::OutputSet outputs;  // checked now, written at the end
  morphage::OutputSet::checkWritable(a.out);
  if (!a.outColors.empty()) morphage::OutputSet::checkWritable(a.outColors);

  std::vector<morphage::PointMatrix<double>> shapes;
  std::vector<morphage::PointMatrix<double>> colors;
  morphage::TriangleMatrix faces0;
  for (std::size_t k = 0; k < a.meshes.size(); ++k) {
    const auto m = morphage::readMesh<double>(a.meshes[k]);
    if (m.numVertices() == 0) throw morphage::InvalidArgument(a.meshes[k] + ": the mesh has no vertices; nothing to stack");
    if (k == 0) {
      faces0 = m.faces;
    } else {
      if (m.numVertices() != std::size_t(shapes[0].rows()))
        throw morphage::InvalidArgument(a.meshes[k] + ": " + std::to_string(m.numVertices()) + " vertices, " + a.meshes[0] +
                                        " has " + std::to_string(shapes[0].rows()) + " (meshes must be in correspondence)");
      if (m.faces.rows() != faces0.rows() || m.faces != faces0) {
        Eigen::Index f = 0;
        while (f < std::min(m.faces.rows(), faces0.rows()) && m.faces.row(f) == faces0.row(f)) ++f;
        throw morphage::InvalidArgument(a.meshes[k] + ": triangles differ from " + a.meshes[0] + " (first at face " +
                                        std::to_string(f) + "): not the same topology");
      }
    }
    shapes.push_back(m.vertices);
    if (!a.outColors.empty()) {
      if (!m.hasColors()) throw morphage::InvalidArgument(a.meshes[k] + ": no vertex colours, but --out-colors was given");
      colors.push_back(m.colors.template cast<double>());
    }
  }
  const std::size_t n = std::size_t(shapes[0].rows());
  if (a.align == "procrustes") {
    morphage::GeneralizedProcrustesOptions opt;
    opt.withScale = a.scale;
    const auto res = morphage::generalizedProcrustes(shapes, opt);
    if (!res.converged)
      std::fprintf(stderr, "mesh stack: warning: Procrustes stopped after %d iterations (mean change %.2e)\n",
                   res.iterations, res.meanChange);
    shapes = res.aligned;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(Eigen::Index(shapes.size()), Eigen::Index(3 * n));
  for (std::size_t k = 0; k < shapes.size(); ++k)
    X.row(Eigen::Index(k)) = Eigen::Map<const Eigen::RowVectorXd>(shapes[k].data(), Eigen::Index(3 * n));
  outputs.addBytes(a.out, morphage::encodeNpy(X.data(), {std::size_t(X.rows()), std::size_t(X.cols())}));
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C;
  if (!a.outColors.empty()) {
    C.resize(Eigen::Index(colors.size()), Eigen::Index(3 * n));
    for (std::size_t k = 0; k < colors.size(); ++k)
      C.row(Eigen::Index(k)) = Eigen::Map<const Eigen::RowVectorXd>(colors[k].data(), Eigen::Index(3 * n));
    outputs.addBytes(a.outColors, morphage::encodeNpy(C.data(), {std::size_t(C.rows()), std::size_t(C.cols())}));
  }
  outputs.commit();
  if (!a.quiet)
    std::fprintf(stderr, "mesh stack: %zu meshes of %zu vertices -> %s (%zu x %zu)%s\n", shapes.size(), n, a.out.c_str(),
                 shapes.size(), 3 * n, a.align == "procrustes" ? ", Procrustes-aligned" : "");
}

void setup(CLI::App& app) {
  auto* mesh = app.add_subcommand("mesh", "Mesh utilities for model building");
  mesh->require_subcommand(1);
  auto a = std::make_shared<StackArgs>();
  auto* st = mesh->add_subcommand("stack", "meshes in correspondence to data vectors, one per row (x0 y0 z0 x1 ...)");
  st->add_option("--meshes", a->meshes, "meshes with the same topology (.obj, .ply, .off)")->required()->expected(1, -1);
  st->add_option("--align", a->align, "none or procrustes (generalized Procrustes, rigid)")->capture_default_str();
  st->add_flag("--scale", a->scale, "with --align procrustes: also align the scale (similarity)");
  st->add_option("--out", a->out, "m x 3n float64 .npy")->required();
  st->add_option("--out-colors", a->outColors, "m x 3n .npy of the vertex colours (every mesh must have them)");
  st->add_flag("--quiet", a->quiet, "no summary line");
  st->callback([a] { runStack(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
