// `morphage ridge`: the ridge-regression map between two coefficient spaces (thesis eq. 4.25).
//
//   morphage ridge --from A.npy --to B.npy (--lambda L | --lambda auto) --out M.npy
//
// A (p x mf) and B (p x ms) hold one paired sample per ROW; M (ms x mf) maps a source vector to
// its target, beta = M alpha. `--lambda auto` picks lambda by closed-form leave-one-out
// cross-validation. Prints {"lambda": ..., "looError": ...} on stdout.
#include <morphage/core/error.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/ridge_map.hpp>

#include <morphage/io/json.hpp>

#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace {

struct RidgeArgs {
  std::string from, to, lambda, out;
};

void setupRidge(CLI::App& app) {
  auto a = std::make_shared<RidgeArgs>();
  auto* cmd = app.add_subcommand("ridge", "ridge-regression map M = B (A^T A + lambda I)^-1 A^T between coefficient spaces");
  cmd->add_option("--from", a->from, "p x mf .npy, source coefficients, one sample per row")->required();
  cmd->add_option("--to", a->to, "p x ms .npy, target coefficients, one sample per row")->required();
  cmd->add_option("--lambda", a->lambda, "regularisation weight >= 0, or 'auto' (leave-one-out)")->required();
  cmd->add_option("--out", a->out, "ms x mf .npy map (beta = M alpha)")->required();
  cmd->callback([a]() {
    const auto A = morphage::readNpyMatrix<double>(a->from);
    const auto B = morphage::readNpyMatrix<double>(a->to);
    if (A.rows() != B.rows())
      throw morphage_cli::OptionError("ridge: --from has " + std::to_string(A.rows()) + " samples (rows), --to has " +
                                      std::to_string(B.rows()));
    morphage::RidgeMap<double> map;
    if (a->lambda == "auto") {
      map = morphage::RidgeMap<double>::fitAuto(A.transpose(), B.transpose());
    } else {
      double lambda = 0;
      std::size_t used = 0;
      try {
        lambda = std::stod(a->lambda, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != a->lambda.size() || !(lambda >= 0))
        throw morphage_cli::OptionError("ridge: --lambda must be a number >= 0 or 'auto', got '" + a->lambda + "'");
      map = morphage::RidgeMap<double>::fit(A.transpose(), B.transpose(), lambda);
    }
    morphage::writeNpy(a->out, map.matrix());
    morphage::JsonValue j = morphage::JsonValue::object();
    j["lambda"] = map.lambda();
    if (A.rows() >= 2) {
      const double e = morphage::RidgeMap<double>::looError(A.transpose(), B.transpose(), map.lambda());
      j["looError"] = morphage_cli::jsonNumber(e);  // null when it cannot be computed
    }
    std::cout << morphage::toJson(j, -1) << "\n";
  });
}

MORPHAGE_CLI_COMMAND(setupRidge);

}  // namespace
