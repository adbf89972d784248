// `morphage fit-attributes`: change attributes of a face by fitting its model coefficients
// (thesis 4.2, eq. 4.19 with identity and prior terms):
//   morphage fit-attributes --model D --svr NAME=M.model[,NAME=M.model...] --coeffs alpha.npy
//       --set NAME=VALUE[,...] [--keep NAME,...] [--identity L] [--prior L] --out alpha_new.npy
// E(alpha) = sum_i (Phi_i(alpha) - a_i)^2 + L_id ||alpha - alpha_org||^2 + L_p ||alpha||^2 over the
// set attributes (target VALUE) and kept ones (target Phi_i(alpha_org)); others are free.
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/io/pca_model_dir.hpp>
#include <morphage/learn/libsvm_format.hpp>

#include <morphage/io/json.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <set>
#include <string>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace {

using namespace morphage_cli;  // common.hpp helpers

struct FitOptions {
  std::string model, coeffs, out, report;
  std::vector<std::string> svr, set, keep;
  double identity = 0.01, prior = 0.0;
  bool quiet = false;
};

std::vector<std::string> splitCommas(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const auto& s : items) {
    std::size_t pos = 0;
    while (true) {
      const std::size_t c = s.find(',', pos);
      std::string tok = s.substr(pos, c == std::string::npos ? std::string::npos : c - pos);
      if (!tok.empty()) out.push_back(tok);
      if (c == std::string::npos) break;
      pos = c + 1;
    }
  }
  return out;
}

std::pair<std::string, std::string> splitEq(const std::string& s, const std::string& flag) {
  const std::size_t e = s.find('=');
  if (e == std::string::npos || e == 0 || e + 1 == s.size())
    throw morphage_cli::OptionError(flag + ": expected NAME=VALUE, got '" + s + "'");
  return {s.substr(0, e), s.substr(e + 1)};
}

void runFit(const FitOptions& o) {
  morphage::OutputSet::checkWritable(o.out);
  if (!o.report.empty()) morphage::OutputSet::checkWritable(o.report);
  if (!isDirectory(o.model))
    throw morphage::IOError(o.model, "--model must be a folder with mean.npy, basis.npy, stddev.npy (morphage pca build)");
  const Eigen::Index k = morphage::loadPCAModelDir(o.model).numComponents();
  morphage::AttributeFitter fitter(k);
  fitter.setIdentityWeight(o.identity);
  fitter.setPriorWeight(o.prior);
  for (const auto& item : splitCommas(o.svr)) {
    const auto kv = splitEq(item, "--svr");
    fitter.addAttribute(kv.first, morphage::readLibsvmModel<double>(kv.second));
  }
  if (fitter.attributeNames().empty()) throw morphage_cli::OptionError("--svr: no attribute models given");
  std::set<std::string> seen;
  for (const auto& item : splitCommas(o.set)) {
    const auto kv = splitEq(item, "--set");
    char* end = nullptr;
    const double v = std::strtod(kv.second.c_str(), &end);
    if (end != kv.second.c_str() + kv.second.size() || !std::isfinite(v))
      throw morphage_cli::OptionError("--set: '" + kv.second + "' is not a number (for " + kv.first + ")");
    if (!seen.insert(kv.first).second) throw morphage_cli::OptionError("--set/--keep: '" + kv.first + "' given twice");
    fitter.setTarget(kv.first, v);
  }
  for (const auto& name : splitCommas(o.keep)) {
    if (!seen.insert(name).second) throw morphage_cli::OptionError("--set/--keep: '" + name + "' given twice");
    fitter.keep(name);
  }
  if (seen.empty()) throw morphage_cli::OptionError("--set: no attribute targets given");

  const auto C = morphage::readNpyMatrix<double>(o.coeffs);
  const morphage::NpyArray head = morphage::readNpy(o.coeffs);
  const bool oneD = head.shape.size() == 1;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A = C;
  if (oneD) A = C.transpose();
  if (A.cols() != k)
    throw morphage::InvalidArgument(o.coeffs + ": coefficient vectors have " + std::to_string(A.cols()) +
                                    " entries, the model in " + o.model + " has " + std::to_string(k) + " components");
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out(A.rows(), A.cols());
  Json rep = Json::array();
  morphage_cli::ProgressBar bar("fit-attributes", !o.quiet && A.rows() > 1);
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    const Eigen::VectorXd a0 = A.row(r).transpose();
    const auto t0 = std::chrono::steady_clock::now();
    const auto res = fitter.fit(a0);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out.row(r) = res.alpha.transpose();
    const auto before = fitter.predict(a0);
    Json j;
    j["energy"] = res.report.energy;
    j["initial_energy"] = res.report.initialEnergy;
    j["iterations"] = res.report.iterations;
    j["evaluations"] = res.report.evaluations;
    j["converged"] = res.report.converged;
    j["stop_reason"] = res.report.stopReason;
    j["gradient_norm"] = res.report.gradientNorm;
    j["milliseconds"] = ms;
    for (const auto& kv : res.attributes) {
      j["attributes"][kv.first]["before"] = before.at(kv.first);
      j["attributes"][kv.first]["after"] = kv.second;
      if (res.targets.count(kv.first)) j["attributes"][kv.first]["target"] = res.targets.at(kv.first);
    }
    rep.push_back(j);
    if (!o.quiet && A.rows() == 1) {
      std::fprintf(stderr, "fit-attributes: E %.6g -> %.6g in %d iterations (%s, %.1f ms)\n", res.report.initialEnergy,
                   res.report.energy, res.report.iterations, res.report.stopReason.c_str(), ms);
      for (const auto& kv : res.attributes)
        std::fprintf(stderr, "  %s: %.6g -> %.6g%s\n", kv.first.c_str(), before.at(kv.first), kv.second,
                     res.targets.count(kv.first) ? (" (target " + std::to_string(res.targets.at(kv.first)) + ")").c_str() : " (free)");
    }
    bar.draw(morphage::Progress{"fit", std::size_t(r + 1), std::size_t(A.rows())});
  }
  bar.finish();
  morphage::OutputSet outputs;  // coefficients and report as a unit
  if (oneD) outputs.addBytes(o.out, morphage::encodeNpy(out.data(), {std::size_t(k)}));
  else outputs.addBytes(o.out, morphage::encodeNpy(out.data(), {std::size_t(out.rows()), std::size_t(out.cols())}));
  if (!o.report.empty()) outputs.addBytes(o.report, jsonText(oneD ? rep[0] : rep));
  outputs.commit();
}

void setupFitAttributes(CLI::App& app) {
  auto opt = std::make_shared<FitOptions>();
  CLI::App* c = app.add_subcommand("fit-attributes", "fit model coefficients to attribute targets (thesis 4.2)");
  c->add_option("--model", opt->model, "model folder (mean.npy, basis.npy, stddev.npy from `morphage pca build`)")->required();
  c->add_option("--svr", opt->svr, "NAME=M.model[,NAME=M.model...] attribute SVRs over the coefficients")->required();
  c->add_option("--coeffs", opt->coeffs, "alpha_org: coefficients (k .npy, or n x k to fit each row)")->required();
  c->add_option("--set", opt->set, "NAME=VALUE[,...] attribute targets")->required();
  c->add_option("--keep", opt->keep, "NAME[,...] attributes held at their prediction for alpha_org");
  c->add_option("--identity", opt->identity, "lambda_id of ||alpha - alpha_org||^2")->capture_default_str();
  c->add_option("--prior", opt->prior, "lambda_p of ||alpha||^2")->capture_default_str();
  c->add_option("--out", opt->out, "fitted coefficients (.npy, same shape as --coeffs)")->required();
  c->add_option("--report", opt->report, "JSON with energy, iterations, convergence, attributes before/after");
  c->add_flag("--quiet", opt->quiet, "no summary on stderr");
  c->callback([opt] { runFit(*opt); });
}

MORPHAGE_CLI_COMMAND(setupFitAttributes);

}  // namespace
