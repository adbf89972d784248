// `morphage model import IN --out M.h5 [--format auto|bfm2009|statismo|eos]`: a published
// morphable model (Basel Face Model 2009 .mat, statismo 0.8/0.9 files such as BFM 2017/2019, or
// an eos/Surrey .bin) written as one statismo HDF5 file with the groups shape, and color and
// expression where the input has them (the BFM 2017 layout every morphage command reads).
#include <morphage/core/error.hpp>
#include <morphage/core/output_set.hpp>
#include <morphage/model/io/eos_model.hpp>
#include <morphage/model/pca_model.hpp>
#if MORPHAGE_HAVE_HDF5
#include <morphage/model/io/statismo_hdf5.hpp>
#endif
#if MORPHAGE_HAVE_MATIO
#include <morphage/model/io/bfm2009_mat.hpp>
#endif

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "common.hpp"

namespace morphage_cli {

namespace {

struct ImportArgs {
  std::string in, out, format = "auto";
};

/// The file's format from its first bytes (HDF5 and MATLAB signatures), else its extension.
std::string detectModelFormat(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw morphage::IOError(path, "cannot open for reading");
  char head[128] = {0};
  f.read(head, sizeof head);
  const std::size_t n = std::size_t(f.gcount());
  if (n >= 8 && std::memcmp(head, "\x89HDF\r\n\x1a\n", 8) == 0) return "statismo";  // HDF5 (MATLAB v7.3 too)
  if (n >= 116 && std::memcmp(head, "MATLAB 5.0 MAT-file", 19) == 0) return "bfm2009";
  const std::string ext = lowerExtension(path);
  if (ext == ".mat") return "bfm2009";
  if (ext == ".bin") return "eos";
  if (ext == ".h5" || ext == ".hdf5") return "statismo";
  throw morphage::InvalidArgument(path + ": cannot tell the model format (not HDF5, not a MATLAB file, extension '" + ext +
                                  "'); give --format bfm2009, statismo or eos");
}

#if MORPHAGE_HAVE_HDF5
struct ImportedPart {
  std::string group;
  morphage::StatismoModel<double> model;
};

std::vector<ImportedPart> importParts(const ImportArgs& a, const std::string& format) {
  std::vector<ImportedPart> parts;
  if (format == "eos") {
    const morphage::EosModel m = morphage::readEosModel(a.in);
    const Eigen::Index nv = m.shape.dimension() / 3;
    morphage::StatismoModel<double> s;
    s.model = m.shape;
    s.points = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(m.shape.mean().data(), nv, 3);
    s.cells = m.triangles;
    parts.push_back({"shape", s});
    if (m.color) parts.push_back({"color", {*m.color, s.points, s.cells}});
    if (m.expression) parts.push_back({"expression", {*m.expression, s.points, s.cells}});
    // What a statismo file cannot hold is said, not dropped in silence.
    if (m.blendshapes)
      std::fprintf(stderr, "model import: warning: %s: its %zu expression blendshapes are not written (statismo holds PCA models "
                   "only)\n", a.in.c_str(), m.blendshapes->names.size());
    if (!m.landmarks.empty())
      std::fprintf(stderr, "model import: warning: %s: its %zu landmark definitions are not written\n", a.in.c_str(), m.landmarks.size());
    if (m.textureCoordinates.rows() > 0)
      std::fprintf(stderr, "model import: warning: %s: its texture coordinates are not written\n", a.in.c_str());
    return parts;
  }
  if (format == "bfm2009") {
#if MORPHAGE_HAVE_MATIO
    const auto m = morphage::readBfm2009<double>(a.in);
    const Eigen::Index nv = m.numVertices();
    morphage::StatismoModel<double> s;
    s.model = m.shape();
    s.points = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(m.shape().mean().data(), nv, 3);
    s.cells = m.triangles().template cast<std::int32_t>();
    parts.push_back({"shape", s});
    if (m.hasColor()) parts.push_back({"color", {m.color(), s.points, s.cells}});
    return parts;
#else
    throw morphage::InvalidArgument(a.in + ": this morphage was built without matio (BFM 2009 .mat files)");
#endif
  }
  for (const std::string& g : morphage::statismoGroups(a.in)) {
    const std::string name = g.empty() ? std::string("shape") : g;
    if (name != "shape" && name != "color" && name != "expression") continue;
    parts.push_back({name, morphage::readStatismoModel<double>(a.in, g)});
  }
  if (parts.empty()) throw morphage::ParseError(a.in, -1, -1, "no statismo model (shape, color or expression) in this HDF5 file");
  return parts;
}
#endif

void runImport(const ImportArgs& a) {
  if (a.format != "auto" && a.format != "bfm2009" && a.format != "statismo" && a.format != "eos")
    throw OptionError("--format must be auto, bfm2009, statismo or eos, got '" + a.format + "'");
  const std::string ext = lowerExtension(a.out);
  if (ext != ".h5" && ext != ".hdf5") throw OptionError("--out must be a statismo .h5 file, got " + a.out);
  morphage::OutputSet::checkWritable(a.out);
#if MORPHAGE_HAVE_HDF5
  const std::string format = a.format == "auto" ? detectModelFormat(a.in) : a.format;
  const std::vector<ImportedPart> parts = importParts(a, format);
  morphage::OutputSet out;
  out.stageFile(a.out, [&](const std::string& tmp) {
    morphage::StatismoWriteOptions o;
    for (const ImportedPart& p : parts) {
      morphage::writeStatismoModel(tmp, p.model, p.group, o);
      o.append = true;
    }
  });
  out.commit();
  std::string summary;
  for (const ImportedPart& p : parts)
    summary += (summary.empty() ? "" : ", ") + p.group + " " + std::to_string(p.model.model.numComponents()) + " components";
  std::fprintf(stderr, "model import: %s (%s): %ld vertices, %ld triangles; %s -> %s\n", a.in.c_str(), format.c_str(),
               long(parts[0].model.points.rows()), long(parts[0].model.cells.rows()), summary.c_str(), a.out.c_str());
#else
  throw morphage::InvalidArgument("model import: this morphage was built without HDF5 (statismo files)");
#endif
}

void setupModel(CLI::App& app) {
  auto* model = app.add_subcommand("model", "Morphable models from other projects");
  model->require_subcommand(1);
  auto a = std::make_shared<ImportArgs>();
  auto* imp = model->add_subcommand("import", "a BFM 2009 .mat, statismo (BFM 2017/2019) or eos .bin model as a statismo .h5 file");
  imp->add_option("IN", a->in, "the model file")->required();
  imp->add_option("--out", a->out, "statismo .h5 file (groups shape, color, expression)")->required();
  imp->add_option("--format", a->format, "auto (by signature and extension), bfm2009, statismo or eos")->capture_default_str();
  imp->callback([a] { runImport(*a); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setupModel);

}  // namespace morphage_cli
