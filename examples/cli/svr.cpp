// `morphage svr train|grid|predict`: nu-SVR with an RBF kernel on .npy data (one sample per row),
// models in LIBSVM's model-file format (interchangeable with svm-train / svm-predict).
#include <morphage/io/npy.hpp>
#include <morphage/learn/grid_search.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>

#include <morphage/io/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace {

using morphage_cli::parseNumbers;
using morphage_cli::Json;
using morphage_cli::jsonNumber;
using morphage_cli::jsonObject;
using morphage_cli::jsonText;

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct SvrOptions {
  std::string x, y, out, model, grad;
  double nu = 0.5, c = 1.0, gamma = 0.0, eps = 1e-3;
  int folds = 10;
  std::uint64_t seed = 0;
  std::string cRange = "-5:15:2", gammaRange = "3:-15:-2", nuList = "0.5";
  std::string precision = "float";
  std::string gridOut;
  bool quiet = false, trainBest = false;
};

/// "start:stop:step" (log2 exponents, stop included as in LIBSVM's grid.py) or a single value.
std::vector<double> parseRange(const std::string& s, const std::string& flag) {
  const std::vector<double> parts = parseNumbers(s, ':', flag, "start:stop:step (log2 exponents)");
  if (parts.size() == 1) return parts;
  if (parts.size() != 3)
    throw morphage_cli::OptionError(flag + ": expected start:stop:step (log2 exponents), got '" + s + "'");
  return morphage::rangeInclusive(parts[0], parts[1], parts[2]);
}

std::vector<double> parseList(const std::string& s, const std::string& flag) {
  return parseNumbers(s, ',', flag, "comma-separated numbers");
}

void loadXY(const SvrOptions& o, RowMatrix& X, Eigen::VectorXd& y) {
  X = morphage::readNpyMatrix<double>(o.x);
  y = morphage::readNpyVector<double>(o.y);
  if (y.size() != X.rows())
    throw morphage::InvalidArgument(o.y + ": " + std::to_string(y.size()) + " targets for " +
                                    std::to_string(X.rows()) + " samples in " + o.x);
}

void runTrain(const SvrOptions& o) {
  RowMatrix X;
  Eigen::VectorXd y;
  loadXY(o, X, y);
  morphage::NuSVRParams p;
  p.nu = o.nu;
  p.C = o.c;
  p.gamma = o.gamma;
  p.eps = o.eps;
  if (!(o.gamma > 0) || !std::isfinite(o.gamma))
    throw morphage_cli::OptionError("--gamma must be a positive number (K = exp(-gamma |a-b|^2)), got " + std::to_string(o.gamma));
  if (!(o.nu > 0 && o.nu <= 1)) throw morphage_cli::OptionError("--nu must be in (0, 1], got " + std::to_string(o.nu));
  if (!(o.c > 0) || !std::isfinite(o.c)) throw morphage_cli::OptionError("--c must be a positive number, got " + std::to_string(o.c));
  if (!(o.eps > 0) || !std::isfinite(o.eps)) throw morphage_cli::OptionError("--eps must be a positive number, got " + std::to_string(o.eps));
  if (o.precision == "float") p = p.roundedToFloat();
  else if (o.precision != "double")
    throw morphage_cli::OptionError("--param-precision: expected float or double, got '" + o.precision + "'");
  morphage::NuSVRReport rep;
  morphage_cli::ProgressBar bar("svr train", !o.quiet);
  const auto m = morphage::trainNuSVR(X, y, p, &rep, bar.callback());
  bar.finish();
  morphage::writeLibsvmModel(o.out, m);
  if (!o.quiet)
    std::fprintf(stderr, "svr train: %ld iterations%s, %ld support vectors (%ld at C), rho %.10g, epsilon %.6g\n",
                 rep.iterations, rep.converged ? "" : " (iteration limit)", rep.numSV, rep.numBoundedSV, rep.rho,
                 rep.epsilon);
}

void runGrid(const SvrOptions& o) {
  RowMatrix X;
  Eigen::VectorXd y;
  loadXY(o, X, y);
  const auto cs = parseRange(o.cRange, "--c-range");
  const auto gs = parseRange(o.gammaRange, "--gamma-range");
  const auto nus = parseList(o.nuList, "--nu");
  morphage::NuSVRParams base;
  base.eps = o.eps;
  morphage_cli::ProgressBar bar("svr grid", !o.quiet);
  if (o.trainBest) morphage::OutputSet::checkWritable(o.out);
  if (!o.gridOut.empty()) {
    if (!o.trainBest) throw morphage_cli::OptionError("--grid-out goes with --train-best (without it the grid is --out)");
    morphage::OutputSet::checkWritable(o.gridOut);
  }
  const auto res = morphage::gridSearchNuSVR(X, y, cs, gs, nus, o.folds, o.seed, base, bar.callback());
  bar.finish();
  Json j;
  j["folds"] = o.folds;
  j["seed"] = morphage_cli::jsonUnsigned(o.seed);
  j["samples"] = X.rows();
  j["features"] = X.cols();
  j["eps"] = jsonNumber(o.eps);
  auto cell = [](const morphage::GridCell& c) {
    return jsonObject({{"log2c", jsonNumber(c.log2C)},
                       {"log2g", jsonNumber(c.log2Gamma)},
                       {"c", jsonNumber(c.C)},
                       {"gamma", jsonNumber(c.gamma)},
                       {"nu", jsonNumber(c.nu)},
                       {"mse", jsonNumber(c.mse)},
                       {"correlation", jsonNumber(c.correlation)},  // null when the predictions are constant
                       {"squared_correlation", jsonNumber(c.squaredCorrelation)}});
  };
  j["cells"] = Json::array();
  for (const auto& c : res.cells) j["cells"].push_back(cell(c));
  j["best"] = cell(res.cells[res.best]);
  const std::string text = jsonText(j);
  // --train-best: --out is the model trained on all data with the best cell, the grid goes to
  // --grid-out (optional); both are written as a unit.
  morphage::OutputSet outputs;
  if (o.trainBest) {
    const auto& b = res.cells[res.best];
    morphage::NuSVRParams p = base;
    p.nu = b.nu;
    p.C = b.C;
    p.gamma = b.gamma;
    morphage::NuSVRReport rep;
    const auto model = morphage::trainNuSVR(X, y, p, &rep);
    outputs.addBytes(o.out, morphage::formatLibsvmModel(model));
    if (!o.gridOut.empty()) outputs.addBytes(o.gridOut, text);
  } else {
    outputs.addBytes(o.out, text);
  }
  outputs.commit();
  if (!o.quiet) {
    const auto& b = res.cells[res.best];
    std::fprintf(stderr, "svr grid: best log2c %g log2g %g nu %g: mse %.6g, correlation %.4f\n", b.log2C, b.log2Gamma,
                 b.nu, b.mse, b.correlation);
  }
}

void runPredict(const SvrOptions& o) {
  const auto m = morphage::readLibsvmModel<double>(o.model);
  const RowMatrix X = morphage::readNpyMatrix<double>(o.x);
  if (X.cols() < m.dimension())
    throw morphage::InvalidArgument(o.x + ": samples have " + std::to_string(X.cols()) + " features, the model " +
                                    o.model + " uses " + std::to_string(m.dimension()));
  Eigen::VectorXd v;
  RowMatrix G;
  if (m.numSupportVectors() == 0) {
    v = Eigen::VectorXd::Constant(X.rows(), -m.rho);
    G = RowMatrix::Zero(X.rows(), X.cols());
  } else {
    const morphage::SVRGradient<double> sg(m, X.cols());
    // Batches keep the n x nsv distance matrix small.
    v.resize(X.rows());
    if (!o.grad.empty()) G.resize(X.rows(), X.cols());
    const Eigen::Index batch = 1024;
    for (Eigen::Index s = 0; s < X.rows(); s += batch) {
      const Eigen::Index n = std::min(batch, X.rows() - s);
      if (o.grad.empty()) {
        v.segment(s, n) = sg.values(X.middleRows(s, n));
      } else {
        RowMatrix g;
        v.segment(s, n) = sg.valuesAndGradients(X.middleRows(s, n), g);
        G.middleRows(s, n) = g;
      }
    }
  }
  morphage::OutputSet outputs;  // predictions and gradients as a unit
  outputs.addBytes(o.out, morphage::encodeNpy(v.data(), {std::size_t(v.size())}));
  if (!o.grad.empty()) outputs.addBytes(o.grad, morphage::encodeNpy(G.data(), {std::size_t(G.rows()), std::size_t(G.cols())}));
  outputs.commit();
}

void setupSvr(CLI::App& app) {
  auto opt = std::make_shared<SvrOptions>();
  CLI::App* svr = app.add_subcommand("svr", "nu-SVR with RBF kernel (LIBSVM-compatible models)");
  svr->require_subcommand(1);

  CLI::App* train = svr->add_subcommand("train", "train a nu-SVR (svm-train -s 4 -t 2) on X.npy, y.npy");
  train->add_option("--x", opt->x, "samples, one per row (n x d .npy)")->required();
  train->add_option("--y", opt->y, "targets (n .npy)")->required();
  train->add_option("--nu", opt->nu, "nu in (0, 1]")->required();
  train->add_option("--c", opt->c, "C > 0")->required();
  train->add_option("--gamma", opt->gamma, "RBF gamma > 0: K = exp(-gamma |a-b|^2)")->required();
  train->add_option("--eps", opt->eps, "stopping tolerance (LIBSVM -e)")->capture_default_str();
  train->add_option("--out", opt->out, "model file (LIBSVM format)")->required();
  train->add_option("--param-precision", opt->precision,
                    "float: round nu, C, gamma, eps to float as Debian's svm-train does (identical models); "
                    "double: use them as given")
      ->capture_default_str();
  train->add_flag("--quiet", opt->quiet, "no progress or summary");
  train->callback([opt] { runTrain(*opt); });

  CLI::App* grid = svr->add_subcommand("grid", "grid search over C and gamma with k-fold cross-validation");
  grid->add_option("--x", opt->x, "samples, one per row (n x d .npy)")->required();
  grid->add_option("--y", opt->y, "targets (n .npy)")->required();
  grid->add_option("--folds", opt->folds, "number of folds")->capture_default_str();
  grid->add_option("--seed", opt->seed, "seed of the fold assignment")->capture_default_str();
  grid->add_option("--c-range", opt->cRange, "log2(C) as start:stop:step, stop included (grid.py's -log2c)")->capture_default_str();
  grid->add_option("--gamma-range", opt->gammaRange, "log2(gamma) as start:stop:step (grid.py's -log2g)")->capture_default_str();
  grid->add_option("--nu", opt->nuList, "nu values, comma-separated")->capture_default_str();
  grid->add_option("--eps", opt->eps, "stopping tolerance")->capture_default_str();
  grid->add_option("--out", opt->out, "grid.json with mse and correlation per cell (with --train-best: the model)")->required();
  grid->add_flag("--train-best", opt->trainBest, "train on all data with the best cell and write that LIBSVM model to --out");
  grid->add_option("--grid-out", opt->gridOut, "with --train-best: where the grid.json goes");
  grid->add_flag("--quiet", opt->quiet, "no progress or summary");
  grid->callback([opt] { runGrid(*opt); });

  CLI::App* predict = svr->add_subcommand("predict", "evaluate a model (and its gradient) on X.npy");
  predict->add_option("--model", opt->model, "LIBSVM regression model (RBF)")->required();
  predict->add_option("--x", opt->x, "samples, one per row (n x d .npy)")->required();
  predict->add_option("--out", opt->out, "predictions (n .npy, float64)")->required();
  predict->add_option("--grad", opt->grad, "gradients, one row per sample (n x d .npy)");
  predict->callback([opt] { runPredict(*opt); });
}

MORPHAGE_CLI_COMMAND(setupSvr);

}  // namespace
