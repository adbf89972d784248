// `morphage pca build|project|sample`: PCA models (thesis chapter 3) from and to .npy files or
// statismo HDF5 files.
//
//   morphage pca build --samples X.npy --out-dir D [--components K | --variance F] [--unbiased]
//       writes D/mean.npy (n), D/basis.npy (n x k, orthonormal columns), D/stddev.npy (k) and
//       D/model.json (noise variance, normalisation, sample count, total variance);
//       --out model.h5 [--group shape] writes a statismo HDF5 file instead.
//   morphage pca project --model D|model.h5 [--group G] --samples Y.npy --out C.npy
//       coefficients (eq. 3.12) of each row of Y, one row per sample.
//   morphage pca sample --model ... --count N --seed S --out Y.npy
//       N instances with alpha ~ N(0, I), one per row.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/io/atomic_file.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/pca_model.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/io/statismo_hdf5.hpp>
#endif

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <sys/stat.h>

#include "command.hpp"
#include "progress_bar.hpp"

namespace {

using Model = morphage::PCAModel<double>;
using RowMatrix = Model::RowMatrix;

bool isDirectory(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
bool isHdf5Path(const std::string& p) { return endsWith(p, ".h5") || endsWith(p, ".hdf5") || endsWith(p, ".hdf"); }

/// Reads a 2-D float64 C-order .npy straight into the matrix buffer (no intermediate copies:
/// building a model from a 250 MB file should not spend its time copying). Anything else
/// (float32, Fortran order, big endian, 1-D) goes through io::readNpyMatrix.
RowMatrix readSamples(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw morphage::IOError(path, "cannot open for reading");
  char pre[12];
  in.read(pre, 10);
  if (!in || std::memcmp(pre, "\x93NUMPY", 6) != 0) return morphage::io::readNpyMatrix<double>(path);
  const unsigned major = static_cast<unsigned char>(pre[6]);
  std::size_t hlen = 0, hstart = 10;
  if (major == 1) {
    hlen = static_cast<unsigned char>(pre[8]) | (std::size_t(static_cast<unsigned char>(pre[9])) << 8);
  } else if (major == 2 || major == 3) {
    in.read(pre + 10, 2);
    if (!in) return morphage::io::readNpyMatrix<double>(path);
    for (int b = 0; b < 4; ++b) hlen |= std::size_t(static_cast<unsigned char>(pre[8 + b])) << (8 * b);
    hstart = 12;
  } else {
    return morphage::io::readNpyMatrix<double>(path);
  }
  if (hlen > (1u << 20)) return morphage::io::readNpyMatrix<double>(path);
  std::string h(hlen, '\0');
  in.read(&h[0], std::streamsize(hlen));
  if (!in) return morphage::io::readNpyMatrix<double>(path);
  auto has = [&](const char* s) { return h.find(s) != std::string::npos; };
  const bool f8 = has("'descr': '<f8'") || has("\"descr\": \"<f8\"");
  const bool corder = has("'fortran_order': False") || has("\"fortran_order\": False");
  const std::size_t sp = h.find("'shape': (");
  if (!f8 || !corder || sp == std::string::npos) return morphage::io::readNpyMatrix<double>(path);
  unsigned long long rows = 0, cols = 0;
  char close = 0;
  if (std::sscanf(h.c_str() + sp + 10, "%llu, %llu%c", &rows, &cols, &close) != 3 || close != ')')
    return morphage::io::readNpyMatrix<double>(path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const unsigned long long need = rows * cols * 8ull;
  if (cols != 0 && need / cols / 8ull != rows) throw morphage::ParseError::atByte(path, 0, "shape overflows");
  if (size < 0 || std::uint64_t(size) != hstart + hlen + need)
    throw morphage::ParseError::atByte(path, std::int64_t(hstart + hlen),
                                       "shape (" + std::to_string(rows) + ", " + std::to_string(cols) + ") of float64 needs " +
                                           std::to_string(need) + " bytes of data, the file holds " +
                                           std::to_string(std::int64_t(size) - std::int64_t(hstart + hlen)));
  RowMatrix X(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  in.seekg(std::streamoff(hstart + hlen), std::ios::beg);
  if (need > 0 && !in.read(reinterpret_cast<char*>(X.data()), std::streamsize(need)))
    throw morphage::IOError(path, "read failed");
  return X;  // finiteness is checked by the model builder / projection
}

/// .npy header for float64 data of the given shape.
std::string npyHeader(const std::vector<std::size_t>& shape, bool fortran) {
  std::string shp = "(";
  for (std::size_t d = 0; d < shape.size(); ++d) shp += (d ? ", " : "") + std::to_string(shape[d]);
  shp += shape.size() == 1 ? ",)" : ")";
  std::string header = std::string("{'descr': '<f8', 'fortran_order': ") + (fortran ? "True" : "False") +
                       ", 'shape': " + shp + ", }";
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  return out + header;
}

/// Writes float64 elements (in the given storage order) atomically without an intermediate copy.
void writeDoubles(const std::string& path, const double* data, const std::vector<std::size_t>& shape, bool fortran) {
  std::size_t n = 1;
  for (auto s : shape) n *= s;
  const std::string head = npyHeader(shape, fortran);
  morphage::io::writeAtomically(path, [&](std::ostream& o) {
    o.write(head.data(), std::streamsize(head.size()));
    o.write(reinterpret_cast<const char*>(data), std::streamsize(n * sizeof(double)));
  });
}

void writeModelDir(const Model& model, const std::string& dir, bool unbiased) {
  if (!isDirectory(dir)) {
    if (::mkdir(dir.c_str(), 0777) != 0 && !isDirectory(dir)) throw morphage::IOError(dir, "cannot create directory");
  }
  const std::size_t n = std::size_t(model.dimension()), k = std::size_t(model.numComponents());
  writeDoubles(dir + "/mean.npy", model.mean().data(), {n}, false);
  // The basis is column-major in memory: store it as a Fortran-order (n, k) array, which numpy
  // loads as the same n x k matrix.
  writeDoubles(dir + "/basis.npy", model.basis().data(), {n, k}, true);
  writeDoubles(dir + "/stddev.npy", model.stddev().data(), {k}, false);
  nlohmann::json j;
  j["format"] = "morphage-pca";
  j["dimension"] = n;
  j["components"] = k;
  j["samples"] = model.numSamples();
  j["normalization"] = unbiased ? "1/(m-1)" : "1/m";
  j["noiseVariance"] = double(model.noiseVariance());
  j["totalVariance"] = model.totalVariance();
  const std::string text = j.dump(2) + "\n";
  morphage::io::writeAtomically(dir + "/model.json", [&](std::ostream& o) { o << text; }, false);
}

Model loadModel(const std::string& path, const std::string& group) {
  if (isDirectory(path)) {
    Eigen::VectorXd mean = morphage::io::readNpyVector<double>(path + "/mean.npy");
    const auto B = morphage::io::readNpyMatrix<double>(path + "/basis.npy");
    Eigen::VectorXd sd = morphage::io::readNpyVector<double>(path + "/stddev.npy");
    if (B.rows() != mean.size() || B.cols() != sd.size())
      throw morphage::InvalidArgument(path + ": basis.npy is " + std::to_string(B.rows()) + " x " +
                                      std::to_string(B.cols()) + ", expected " + std::to_string(mean.size()) + " x " +
                                      std::to_string(sd.size()) + " (mean.npy x stddev.npy)");
    double noise = 0;
    std::ifstream js(path + "/model.json");
    if (js) {
      try {
        nlohmann::json j;
        js >> j;
        noise = j.value("noiseVariance", 0.0);
      } catch (const std::exception& e) {
        throw morphage::ParseError(path + "/model.json", -1, -1, e.what());
      }
    }
    return Model(std::move(mean), Eigen::MatrixXd(B), std::move(sd), noise);
  }
  if (isHdf5Path(path)) {
#if MORPHAGE_HAVE_HDF5
    return morphage::io::readStatismoModel<double>(path, group).model;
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
  bool unbiased = false, quiet = false;
};
struct ProjectArgs {
  std::string model, group, samples, out;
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
  build->add_option("--samples", b->samples, "m x n float .npy, one sample per row")->required()->check(CLI::ExistingFile);
  auto* outDir = build->add_option("--out-dir", b->outDir, "write D/mean.npy, D/basis.npy, D/stddev.npy");
  auto* out = build->add_option("--out", b->out, "write a statismo HDF5 file instead");
  outDir->excludes(out);
  build->add_option("--group", b->group, "HDF5 group prefix, e.g. shape (Basel Face Model 2017 layout)")->needs(out);
  auto* comps = build->add_option("--components", b->components, "keep at most K components")->check(CLI::PositiveNumber);
  auto* var = build->add_option("--variance", b->variance, "keep the fewest components explaining this fraction (0, 1]")
                  ->check(CLI::Range(0.0, 1.0));
  comps->excludes(var);
  build->add_flag("--unbiased", b->unbiased, "normalise the covariance by 1/(m-1) (statismo, BFM) instead of 1/m");
  build->add_flag("--quiet", b->quiet, "no progress bar");
  build->callback([b]() {
    if (b->outDir.empty() && b->out.empty()) throw morphage::InvalidArgument("pca build: give --out-dir D or --out model.h5");
    if (b->variance < 0 || (b->variance == 0 && false)) throw morphage::InvalidArgument("pca build: bad --variance");
    RowMatrix X = readSamples(b->samples);
    morphage::PCABuildOptions opt;
    opt.maxComponents = b->components;
    if (b->variance > 0) opt.varianceFraction = b->variance;
    opt.normalization = b->unbiased ? morphage::PCANormalization::Unbiased : morphage::PCANormalization::Biased;
    morphage_cli::ProgressBar bar("pca build", !b->quiet);
    opt.progress = bar.callback();
    const Model model = Model::buildInPlace(X, opt);
    bar.finish();
    X.resize(0, 0);
    if (!b->outDir.empty()) {
      writeModelDir(model, b->outDir, b->unbiased);
    } else {
#if MORPHAGE_HAVE_HDF5
      morphage::io::StatismoModel<double> sm;
      sm.model = model;
      morphage::io::writeStatismoModel(b->out, sm, b->group);
#else
      throw morphage::InvalidArgument(b->out + ": this morphage was built without HDF5 support");
#endif
    }
  });

  auto p = std::make_shared<ProjectArgs>();
  auto* proj = pca->add_subcommand("project", "coefficients (eq. 3.12) of samples, one per row");
  proj->add_option("--model", p->model, "model directory or statismo .h5 file")->required()->check(CLI::ExistingPath);
  proj->add_option("--group", p->group, "HDF5 group prefix (shape, color, expression)");
  proj->add_option("--samples", p->samples, "p x n .npy, one sample per row")->required()->check(CLI::ExistingFile);
  proj->add_option("--out", p->out, "p x k coefficients .npy")->required();
  proj->callback([p]() {
    const Model model = loadModel(p->model, p->group);
    const RowMatrix Y = readSamples(p->samples);
    const RowMatrix C = model.coefficientsOfRows(Y);
    morphage::io::writeNpy(p->out, C);
  });

  auto s = std::make_shared<SampleArgs>();
  auto* samp = pca->add_subcommand("sample", "random instances with alpha ~ N(0, I), one per row");
  samp->add_option("--model", s->model, "model directory or statismo .h5 file")->required()->check(CLI::ExistingPath);
  samp->add_option("--group", s->group, "HDF5 group prefix (shape, color, expression)");
  samp->add_option("--count", s->count, "number of samples")->required()->check(CLI::PositiveNumber);
  samp->add_option("--seed", s->seed, "random seed")->required();
  samp->add_option("--out", s->out, "N x n .npy")->required();
  samp->callback([s]() {
    const Model model = loadModel(s->model, s->group);
    morphage::Random rng(s->seed);
    RowMatrix Y(s->count, model.dimension());
    for (long i = 0; i < s->count; ++i) Y.row(i) = model.sample(rng).transpose();
    morphage::io::writeNpy(s->out, Y);
  });
}

MORPHAGE_CLI_COMMAND(setupPca);

}  // namespace
