// `morphage pca build|project|sample`: PCA models (thesis chapter 3) from and to .npy files or
// statismo HDF5 files.
//
//   morphage pca build --samples X.npy --out-dir D [--components K | --variance F] [--unbiased]
//       writes D/mean.npy (n), D/basis.npy (n x k, orthonormal columns), D/stddev.npy (k) and
//       D/model.json (noise variance, normalisation, sample count, total variance);
//       --out model.h5 [--group shape] writes a statismo HDF5 file instead.
//       --method randomized --components K [--power-iterations Q] [--oversampling P] [--seed S] [--sketch gaussian|sparse]
//       computes the top K components by randomized PCA (model/randomized_pca.hpp) and writes
//       the same files; --float computes in single precision (either method; files stay float64).
//   morphage pca project --model D|model.h5 [--group G] --samples Y.npy --out C.npy
//       coefficients (eq. 3.12) of each row of Y, one row per sample.
//   morphage pca sample --model ... --count N --seed S --out Y.npy
//       N instances with alpha ~ N(0, I), one per row.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/pca_model.hpp>
#include <morphage/model/randomized_pca.hpp>
#include <morphage/model/io/pca_model_dir.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/model/io/statismo_hdf5.hpp>
#endif

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <type_traits>

#include <morphage/io/mesh_io.hpp>
#include <morphage/geometry/triangle_mesh.hpp>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace {

using namespace morphage_cli;  // common.hpp helpers

using Model = morphage::PCAModel<double>;
using RowMatrix = Model::RowMatrix;

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
bool isHdf5Path(const std::string& p) { return endsWith(p, ".h5") || endsWith(p, ".hdf5") || endsWith(p, ".hdf"); }

void writeModelDir(const Model& model, const std::string& outDir, bool unbiased) {
  morphage::PCAModelDirInfo info;
  info.unbiased = unbiased;
  morphage::savePCAModelDir(outDir, model, info);
}

Model loadModel(const std::string& path, const std::string& group) {
  if (isDirectory(path)) return morphage::loadPCAModelDir(path);
  if (isHdf5Path(path)) {
#if MORPHAGE_HAVE_HDF5
    return morphage::readStatismoModel<double>(path, group).model;
#else
    (void)group;
    throw morphage::InvalidArgument(path + ": this morphage was built without HDF5 support");
#endif
  }
  throw morphage::InvalidArgument("--model " + path + ": expected a model directory (mean.npy, basis.npy, stddev.npy) or a .h5 file");
}

struct BuildArgs {
  std::string samples, outDir, out, group = "";
  long components = 0;
  double variance = 0;
  bool unbiased = false, quiet = false, useFloat = false;
  std::string method = "exact";
  int powerIterations = 2;
  long oversampling = 10;
  std::uint64_t seed = 0;
  std::string sketch = "gaussian";
};

/// Reads the samples in scalar S and builds the model by the chosen method; the model is
/// returned in double for the writers.
template <class S>
Model buildModelAs(const BuildArgs& b, const morphage::ProgressCallback& progress) {
  // Samples as the columns of an n x m matrix: the file's own layout, read without a copy; the
  // exact build then computes the basis into the same memory, the randomized one only reads it.
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> X = morphage::readNpyTransposed<S>(b.samples);
  const auto normalization = b.unbiased ? morphage::PCANormalization::Unbiased : morphage::PCANormalization::Biased;
  morphage::PCAModel<S> model;
  if (b.method == "randomized") {
    morphage::RandomizedPCAOptions ro;
    ro.components = b.components;
    ro.oversampling = b.oversampling;
    ro.powerIterations = b.powerIterations;
    ro.seed = b.seed;
    ro.sparseNonzeros = b.sketch == "sparse" ? 8 : 0;
    ro.normalization = normalization;
    ro.progress = progress;
    model = morphage::randomizedPCAFromColumns<S>(X, ro);
  } else {
    morphage::PCABuildOptions opt;
    opt.maxComponents = b.components;
    if (b.variance > 0) opt.varianceFraction = b.variance;
    opt.normalization = normalization;
    opt.progress = progress;
    model = morphage::PCAModel<S>::buildFromColumnsInPlace(X, opt);
  }
  if constexpr (std::is_same<S, double>::value)
    return model;
  else
    return model.template cast<double>();
}
struct ProjectArgs {
  std::string model, group, samples, out;
};
struct InstanceArgs {
  std::string model, group, coefficients, templ, outDir, prefix = "instance_";
};
struct SampleArgs {
  std::string model, group, out;
  long count = 1;
  std::uint64_t seed = 0;
};

void setupPca(CLI::App& app) {
  auto* pca = app.add_subcommand("pca", "PCA models: build, project, sample (thesis chapter 3)");
  pca->require_subcommand(1);

  auto b = std::make_shared<BuildArgs>();
  auto* build = pca->add_subcommand("build", "build a PCA model from samples, one per row");
  build->add_option("--samples", b->samples, "m x n float .npy, one sample per row")->required();
  auto* outDir = build->add_option("--out-dir", b->outDir, "write D/mean.npy, D/basis.npy, D/stddev.npy");
  auto* out = build->add_option("--out", b->out, "write a statismo HDF5 file instead");
  outDir->excludes(out);
  build->add_option("--group", b->group, "HDF5 group prefix, e.g. shape (Basel Face Model 2017 layout)")->needs(out);
  auto* comps = build->add_option("--components", b->components, "keep at most K components")->check(CLI::PositiveNumber);
  auto* var = build->add_option("--variance", b->variance, "keep the fewest components explaining this fraction (0, 1]");
  comps->excludes(var);
  build->add_flag("--unbiased", b->unbiased, "normalise the covariance by 1/(m-1) (statismo, BFM) instead of 1/m");
  build->add_flag("--quiet", b->quiet, "no progress bar");
  build->add_option("--method", b->method, "exact (default) or randomized (top --components only)")
      ->check(CLI::IsMember({"exact", "randomized"}));
  build->add_option("--power-iterations", b->powerIterations, "randomized: power iterations Q in [0, 20] (default 2)");
  build->add_option("--oversampling", b->oversampling, "randomized: extra random columns P >= 0 (default 10)");
  build->add_option("--seed", b->seed, "randomized: seed of the random test matrix (default 0)");
  build->add_option("--sketch", b->sketch, "randomized: test matrix, gaussian (default) or sparse (8 signs per sample, one product fewer, "
                                           "about twice the error at the same Q)")
      ->check(CLI::IsMember({"gaussian", "sparse"}));
  build->add_flag("--float", b->useFloat, "compute in single precision (half the memory; files stay float64)");
  build->callback([b, build]() {
    if (b->outDir.empty() && b->out.empty()) throw morphage_cli::OptionError("pca build: give --out-dir D or --out model.h5");
    if (!b->out.empty()) morphage::OutputSet::checkWritable(b->out);  // before the long work
    if (!b->outDir.empty() && std::filesystem::exists(b->outDir) && !std::filesystem::is_directory(b->outDir))
      throw morphage::IOError(b->outDir, "exists and is not a directory");
    if (build->count("--variance") && !(b->variance > 0 && b->variance <= 1))
      throw morphage_cli::OptionError("pca build: --variance must be a fraction in (0, 1], got " + std::to_string(b->variance));
    const auto h = morphage::readNpyHeader(b->samples);
    if (h.shape.size() != 2)
      throw morphage::InvalidArgument(b->samples + ": expected a 2-D array (m samples x n values), got " +
                                      std::to_string(h.shape.size()) + "-D");
    const bool randomized = b->method == "randomized";
    for (const char* opt : {"--power-iterations", "--oversampling", "--seed", "--sketch"})
      if (!randomized && build->count(opt))
        throw morphage::InvalidArgument(std::string("pca build: ") + opt + " needs --method randomized");
    if (randomized) {
      const long m = long(h.shape[0]), n = long(h.shape[1]), mn = std::min(m, n);
      if (!build->count("--components"))
        throw morphage_cli::OptionError("pca build --method randomized: give --components K (1.." + std::to_string(mn) + ")");
      if (build->count("--variance"))
        throw morphage_cli::OptionError("pca build: --variance needs --method exact (randomized keeps --components K)");
      if (b->components < 1 || b->components > mn)
        throw morphage_cli::OptionError("pca build: --components " + std::to_string(b->components) + " outside [1, " +
                                        std::to_string(mn) + "] = [1, min(m, n)] for " + b->samples + " (" +
                                        std::to_string(m) + " x " + std::to_string(n) + ")");
      if (b->powerIterations < 0 || b->powerIterations > 20)
        throw morphage_cli::OptionError("pca build: --power-iterations " + std::to_string(b->powerIterations) +
                                        " outside [0, 20]");
      if (b->oversampling < 0)
        throw morphage_cli::OptionError("pca build: --oversampling must be >= 0, got " + std::to_string(b->oversampling));
    }
    morphage_cli::ProgressBar bar("pca build", !b->quiet);
    const Model model = b->useFloat ? buildModelAs<float>(*b, bar.callback()) : buildModelAs<double>(*b, bar.callback());
    bar.finish();
    if (model.numComponents() == 0)
      throw morphage::NumericalError("pca build: " + b->samples + " has no variance (all samples are equal): a model "
                                     "without components would explain nothing");
    if (!b->outDir.empty()) {
      writeModelDir(model, b->outDir, b->unbiased);
    } else {
#if MORPHAGE_HAVE_HDF5
      morphage::StatismoModel<double> sm;
      sm.model = model;
      morphage::writeStatismoModel(b->out, sm, b->group);
#else
      throw morphage::InvalidArgument(b->out + ": this morphage was built without HDF5 support");
#endif
    }
  });

  auto p = std::make_shared<ProjectArgs>();
  auto* proj = pca->add_subcommand("project", "coefficients (eq. 3.12) of samples, one per row");
  proj->add_option("--model", p->model, "model directory or statismo .h5 file")->required();
  proj->add_option("--group", p->group, "HDF5 group prefix (shape, color, expression)");
  proj->add_option("--samples", p->samples, "p x n .npy, one sample per row")->required();
  proj->add_option("--out", p->out, "p x k coefficients .npy")->required();
  proj->callback([p]() {
    const Model model = loadModel(p->model, p->group);
    const RowMatrix Y = morphage::readNpyMatrix<double>(p->samples);
    const RowMatrix C = model.coefficientsOfRows(Y);
    morphage::writeNpy(p->out, C);
  });

  auto s = std::make_shared<SampleArgs>();
  auto* samp = pca->add_subcommand("sample", "random instances with alpha ~ N(0, I), one per row");
  samp->add_option("--model", s->model, "model directory or statismo .h5 file")->required();
  samp->add_option("--group", s->group, "HDF5 group prefix (shape, color, expression)");
  samp->add_option("--count", s->count, "number of samples")->required()->check(CLI::PositiveNumber);
  samp->add_option("--seed", s->seed, "random seed")->required();
  samp->add_option("--out", s->out, "N x n .npy")->required();
  samp->callback([s]() {
    const Model model = loadModel(s->model, s->group);
    morphage_cli::requireMemory(2 * 8.0 * double(s->count) * double(model.dimension()),
                                "pca sample --count " + std::to_string(s->count));
    morphage::Random rng(s->seed);
    RowMatrix Y(s->count, model.dimension());
    for (long i = 0; i < s->count; ++i) Y.row(i) = model.sample(rng).transpose();
    morphage::writeNpy(s->out, Y);
  });
}

/// `pca instance`: one mesh per row of coefficients (the inverse of `pca project`), with the
/// template's faces and UVs; written as a unit into --out-dir.
void runInstance(const InstanceArgs& a) {
  if (a.prefix.find_first_of("/\\") != std::string::npos || a.prefix == "." || a.prefix == "..")
    throw CLI::ValidationError("--prefix", "'" + a.prefix + "' is a file name prefix; it may not name another folder");
  const Model model = loadModel(a.model, a.group);
  const RowMatrix C = morphage::readNpyMatrix<double>(a.coefficients);
  if (C.cols() != model.numComponents())
    throw morphage::InvalidArgument(a.coefficients + ": " + std::to_string(C.cols()) + " coefficients per row, the model has " +
                                    std::to_string(model.numComponents()) + " components");
  morphage::TriangleMesh<double> templ = morphage::readMesh<double>(a.templ);
  if (3 * templ.numVertices() != std::size_t(model.dimension()))
    throw morphage::InvalidArgument(a.templ + ": " + std::to_string(templ.numVertices()) + " vertices (x3 = " +
                                    std::to_string(3 * templ.numVertices()) + "), the model's dimension is " +
                                    std::to_string(model.dimension()));
  const int digits = std::max(4, int(std::to_string(std::max<Eigen::Index>(C.rows() - 1, 0)).size()));
  const std::string ext = lowerExtension(a.templ) == ".ply" || lowerExtension(a.templ) == ".off" ? lowerExtension(a.templ) : ".obj";
  std::vector<morphage::TriangleMesh<double>> meshes;
  for (Eigen::Index i = 0; i < C.rows(); ++i) {
    const Eigen::VectorXd v = model.instance(C.row(i).transpose());
    morphage::TriangleMesh<double> m = templ;
    using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
    m.vertices = Eigen::Map<const Rows3>(v.data(), templ.vertices.rows(), 3);
    m.normals.resize(0, 3);  // the template's normals do not belong to the new shape
    meshes.push_back(std::move(m));
  }
  morphage::writeDirectoryFiles(a.outDir, [&](const std::string& dir) {
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      std::string id = std::to_string(i);
      id.insert(0, std::size_t(std::max(0, digits - int(id.size()))), '0');
      morphage::writeMesh(dir + "/" + a.prefix + id + ext, meshes[i]);
    }
  });
  std::fprintf(stderr, "pca instance: %lld meshes of %zu vertices -> %s\n", static_cast<long long>(C.rows()),
               templ.numVertices(), a.outDir.c_str());
}

void setupPcaInstance(CLI::App& app) {
  CLI::App* pca = app.get_subcommand("pca");
  auto a = std::make_shared<InstanceArgs>();
  auto* inst = pca->add_subcommand("instance", "meshes mean + U diag(sigma) alpha, one per row of --coefficients (inverse of project)");
  inst->add_option("--model", a->model, "model directory or statismo .h5 file")->required();
  inst->add_option("--group", a->group, "HDF5 group prefix (shape, color, expression)");
  inst->add_option("--coefficients", a->coefficients, "p x k .npy, alpha in standard deviations (as pca project writes)")
      ->required();
  inst->add_option("--template", a->templ, "mesh whose faces and UVs the instances take (.obj, .ply, .off)")
      ->required();
  inst->add_option("--out-dir", a->outDir, "folder for instance_0000.obj, ... (written as a unit; other files are left alone)")->required();
  inst->add_option("--prefix", a->prefix, "file name prefix")->capture_default_str();
  inst->callback([a]() { runInstance(*a); });
}

MORPHAGE_CLI_COMMAND(setupPca);
MORPHAGE_CLI_COMMAND(setupPcaInstance);

}  // namespace
