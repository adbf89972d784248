/// \file pca_model_dir.hpp
/// The PCA model directory `morphage pca build --out-dir` writes, readable from numpy:
///     mean.npy     (n,)    float64, the mean mu
///     basis.npy    (n, k)  float64 in Fortran order, the orthonormal basis U (columns)
///     stddev.npy   (k,)    float64, the standard deviations sigma of the components
///     model.json   {"format": "morphage-pca", "version": 1, "dimension": n, "components": k,
///                   "samples": m, "normalization": "1/(m-1)" | "1/m", "noiseVariance",
///                   "totalVariance"}
/// An instance is mu + U diag(sigma) alpha. savePCAModelDir writes the four files as a unit (other
/// files in the folder are left alone); loadPCAModelDir checks the shapes against each other and
/// model.json (its version, and no unknown members). Directories written before model.json had a
/// "format" are read as version 1.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/core/output_set.hpp"
#include "morphage/io/json.hpp"
#include "morphage/io/npy.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// What model.json says beyond the arrays.
struct PCAModelDirInfo {
  std::int64_t samples = 0;     ///< training samples m (0: unknown)
  bool unbiased = true;         ///< variances normalised by 1/(m-1) (else 1/m)
  double totalVariance = 0;     ///< trace of the sample covariance (0: unknown)
};

/// Stages the model's files into `out` under `dir` (renamed into place at out.commit()).
template <class Scalar>
void stagePCAModelDir(OutputSet& out, const std::string& dir, const PCAModel<Scalar>& model, const PCAModelDirInfo& info = {}) {
  require(model.dimension() > 0, "savePCAModelDir: the model is empty");
  const Eigen::VectorXd mean = model.mean().template cast<double>();
  const Eigen::MatrixXd basis = model.basis().template cast<double>();
  const Eigen::VectorXd sd = model.stddev().template cast<double>();
  out.stageFile(dir + "/mean.npy", [&](const std::string& p) { writeNpy(p, mean); });
  // Column-major in memory: a Fortran-order (n, k) array numpy loads as the same n x k matrix.
  out.stageFile(dir + "/basis.npy", [&](const std::string& p) { writeNpy(p, basis, true); });
  out.stageFile(dir + "/stddev.npy", [&](const std::string& p) { writeNpy(p, sd); });
  JsonValue j = JsonValue::object();
  j.set("format", "morphage-pca");
  j.set("version", 1);
  j.set("dimension", double(model.dimension()));
  j.set("components", double(model.numComponents()));
  j.set("samples", double(info.samples > 0 ? info.samples : std::int64_t(model.numSamples())));
  j.set("normalization", info.unbiased ? "1/(m-1)" : "1/m");
  j.set("noiseVariance", double(model.noiseVariance()));
  j.set("totalVariance", info.totalVariance > 0 ? info.totalVariance : double(model.totalVariance()));
  out.stage(dir + "/model.json", toJson(j) + "\n");
}

/// Writes the model directory `dir` as a unit (see the file comment).
template <class Scalar>
void savePCAModelDir(const std::string& dir, const PCAModel<Scalar>& model, const PCAModelDirInfo& info = {}) {
  OutputSet out;
  stagePCAModelDir(out, dir, model, info);
  out.commit();
}

/// True when `dir` looks like a PCA model directory (it holds mean.npy).
inline bool isPCAModelDir(const std::string& dir) {
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) && std::filesystem::exists(dir + "/mean.npy", ec);
}

/// Reads a model directory. Throws IOError for a missing file and ParseError naming the file for
/// shapes that disagree, an unsupported version or an unknown model.json member.
inline PCAModel<double> loadPCAModelDir(const std::string& dir, PCAModelDirInfo* info = nullptr) {
  if (!std::filesystem::is_directory(dir))
    throw IOError(dir, "not a PCA model directory (mean.npy, basis.npy, stddev.npy, model.json: morphage pca build)");
  double noise = 0;
  PCAModelDirInfo read;
  const std::string jsonPath = dir + "/model.json";
  Eigen::Index dimension = -1, components = -1;
  if (std::filesystem::exists(jsonPath)) {
    const JsonValue j = readJsonFile(jsonPath);
    if (j.isObject() && j.find("format")) requireFormatVersion(j, "morphage-pca", {1});
    requireKnownMembers(j, {"format", "version", "dimension", "components", "samples", "normalization", "noiseVariance",
                            "totalVariance"});
    noise = j.getDouble("noiseVariance", 0.0);
    if (!(noise >= 0) || !std::isfinite(noise)) throw j.at("noiseVariance").error("must be a finite number >= 0");
    if (j.find("dimension")) dimension = Eigen::Index(j.at("dimension").asInt64());
    if (j.find("components")) components = Eigen::Index(j.at("components").asInt64());
    read.samples = j.find("samples") ? j.at("samples").asInt64() : 0;
    read.unbiased = j.getString("normalization", "1/(m-1)") != "1/m";
    read.totalVariance = j.getDouble("totalVariance", 0.0);
  }
  Eigen::VectorXd mean = readNpyVector<double>(dir + "/mean.npy");
  const Eigen::MatrixXd basis = readNpyMatrix<double>(dir + "/basis.npy");
  Eigen::VectorXd sd = readNpyVector<double>(dir + "/stddev.npy");
  if (basis.rows() != mean.size() || basis.cols() != sd.size())
    throw ParseError(dir + "/basis.npy", -1, -1,
                     std::to_string(basis.rows()) + " x " + std::to_string(basis.cols()) + ", expected " + std::to_string(mean.size()) +
                         " x " + std::to_string(sd.size()) + " (the sizes of mean.npy and stddev.npy)");
  if ((dimension >= 0 && dimension != mean.size()) || (components >= 0 && components != sd.size()))
    throw ParseError(jsonPath, -1, -1,
                     "says " + std::to_string(dimension) + " x " + std::to_string(components) + ", the arrays are " +
                         std::to_string(mean.size()) + " x " + std::to_string(sd.size()));
  if (info) *info = read;
  return PCAModel<double>(std::move(mean), basis, std::move(sd), noise);
}

}  // namespace morphage
