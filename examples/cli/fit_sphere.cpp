// `morphage fit-sphere`: the regularised algebraic sphere fit of the eyeball (thesis 2.3, eq. 2.9).
#include <morphage/core/atomic_file.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/registration/eyeball_fit.hpp>

#include <morphage/io/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace morphage_cli {
namespace {

void run(const std::string& pointsPath, double radius, double weight, const std::string& out) {
  const auto X = morphage::readNpyMatrix<double>(pointsPath);
  if (X.cols() != 3) throw morphage::InvalidArgument(pointsPath + ": expected N x 3 points, got " + std::to_string(X.cols()) + " columns");
  morphage::PointMatrix<double> P = X;
  morphage::SphereFitOptions o;
  o.targetRadius = radius;
  o.weight = weight;
  if (weight > 0 && !(radius > 0)) throw morphage_cli::OptionError("--weight > 0 needs a positive --radius");
  if (radius != 0 && !(weight > 0))
    throw morphage_cli::OptionError("--radius " + std::to_string(radius) +
                                    " has no effect without a prior weight: give --weight > 0 as well");
  if (!std::isfinite(radius) || !std::isfinite(weight) || radius < 0 || weight < 0)
    throw morphage_cli::OptionError("--radius and --weight must be finite and >= 0");
  const morphage::SphereFit f = morphage::fitSphere(P, o);
  Json j;
  j["center"] = jsonArray({f.center.x(), f.center.y(), f.center.z()});
  j["radius"] = f.radius;
  j["iterations"] = f.iterations;
  j["residual"] = f.residual;
  j["rms_distance"] = f.rmsDistance;
  j["converged"] = f.converged;
  j["points"] = P.rows();
  morphage::writeAtomically(out, [&](std::ostream& os) { os << morphage::toJson(j, 2) << "\n"; });
  std::fprintf(stderr, "fit-sphere: %ld points, centre (%.6g, %.6g, %.6g), radius %.6g, %d iterations\n", long(P.rows()),
               f.center.x(), f.center.y(), f.center.z(), f.radius, f.iterations);
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("fit-sphere", "Regularised algebraic sphere fit (eyeball fitting) of N x 3 points");
  auto points = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto radius = std::make_shared<double>(0.0);
  auto weight = std::make_shared<double>(0.0);
  c->add_option("--points", *points, "points, N x 3 .npy")->required();
  c->add_option("--radius", *radius, "desired radius r_d of the prior");
  c->add_option("--weight", *weight, "prior weight lambda_d (0 = unregularised)");
  c->add_option("--out", *out, "sphere.json (center, radius, iterations, residual)")->required();
  c->callback([=] { run(*points, *radius, *weight, *out); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
