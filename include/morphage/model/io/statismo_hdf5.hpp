/// \file statismo_hdf5.hpp
/// statismo HDF5 model files, the format of the Basel Face Model 2017: read and write a PCA
/// model with its triangle-mesh representer, optionally under a group prefix (`shape`, `color`,
/// `expression`). Needs HDF5 (link morphage::hdf5, which defines MORPHAGE_HAVE_HDF5=1).
///
/// Layout (statismo 0.9, datasets under `<group>/`):
///   model/mean           n            float
///   model/pcaBasis       n x k        orthonormal columns (statismo 0.9); U * diag(sqrt(var)) in 0.8
///   model/pcaVariance    k            variances (sigma_i^2)
///   model/noiseVariance  scalar       isotropic PPCA noise
///   representer/points   3 x #V       vertex positions (optional)
///   representer/cells    3 x #F       triangle vertex indices (optional)
///   version/majorVersion, version/minorVersion   (root or group level) int
#pragma once

#if !MORPHAGE_HAVE_HDF5
#error "morphage/model/io/statismo_hdf5.hpp needs HDF5: link the morphage::hdf5 target (defines MORPHAGE_HAVE_HDF5=1)"
#else

#include <hdf5.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/output_set.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// A statismo model: the PCA model plus its mesh representer (empty matrices when absent).
template <class Scalar>
struct StatismoModel {
  PCAModel<Scalar> model;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor> points;        ///< #V x 3, or empty
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> cells;   ///< #F x 3, or empty
};

/// Options of writeStatismoModel.
struct StatismoWriteOptions {
  bool float32 = false;  ///< store float32 (as statismo and BFM 2017 do) instead of float64
  bool append = false;   ///< add the group to an existing file instead of replacing the file
};

namespace detail {

/// Owns an HDF5 handle and closes it with the matching function.
class Handle {
public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), close_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }

private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

/// Silences HDF5's automatic error printing for its lifetime (we report errors ourselves).
class QuietErrors {
public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

inline std::string join(const std::string& group, const std::string& rel) {
  if (group.empty()) return "/" + rel;
  std::string g = group;
  while (!g.empty() && g.back() == '/') g.pop_back();
  if (g.empty() || g[0] != '/') g = "/" + g;
  return g + "/" + rel;
}

/// True when the path (all of its components) exists in the file.
inline bool exists(hid_t file, const std::string& path) {
  std::string cur;
  std::size_t p = 1;
  while (p <= path.size()) {
    const std::size_t q = path.find('/', p);
    cur = path.substr(0, q == std::string::npos ? path.size() : q);
    if (H5Lexists(file, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    if (q == std::string::npos) break;
    p = q + 1;
  }
  return true;
}

/// Reads a dataset of rank <= 2 as doubles in C order; dims returned (scalar: empty).
inline std::vector<double> readDoubles(hid_t file, const std::string& path, const std::string& fileName,
                                       std::vector<hsize_t>& dims) {
  Handle ds(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) throw ParseError(fileName, -1, -1, "missing dataset " + path);
  Handle sp(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  if (rank < 0 || rank > 2)
    throw ParseError(fileName, -1, -1, path + ": expected a scalar, vector or matrix, got rank " + std::to_string(rank));
  dims.assign(std::size_t(rank), 0);
  if (rank > 0) H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr);
  hsize_t total = 1;
  for (hsize_t d : dims) {
    if (d != 0 && total > (hsize_t(1) << 40) / d) throw ParseError(fileName, -1, -1, path + ": dataset too large");
    total *= d;
  }
  Handle type(H5Dget_type(ds.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    throw ParseError(fileName, -1, -1, path + ": expected a numeric dataset");
  std::vector<double> out(static_cast<std::size_t>(total));
  if (total > 0 && H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw IOError(fileName, "reading " + path + " failed");
  return out;
}

inline std::vector<long long> readInts(hid_t file, const std::string& path, const std::string& fileName,
                                       std::vector<hsize_t>& dims) {
  Handle ds(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) throw ParseError(fileName, -1, -1, "missing dataset " + path);
  Handle sp(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  if (rank < 0 || rank > 2) throw ParseError(fileName, -1, -1, path + ": unexpected rank " + std::to_string(rank));
  dims.assign(std::size_t(rank), 0);
  if (rank > 0) H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr);
  hsize_t total = 1;
  for (hsize_t d : dims) {
    if (d != 0 && total > (hsize_t(1) << 40) / d) throw ParseError(fileName, -1, -1, path + ": dataset too large");
    total *= d;
  }
  std::vector<long long> out(static_cast<std::size_t>(total));
  if (total > 0 && H5Dread(ds.get(), H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw IOError(fileName, "reading " + path + " failed");
  return out;
}

inline void writeDataset(hid_t file, const std::string& path, hid_t memType, hid_t fileType, const void* data,
                         const std::vector<hsize_t>& dims, const std::string& fileName) {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle sp(dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle ds(H5Dcreate2(file, path.c_str(), fileType, sp.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) throw IOError(fileName, "cannot create dataset " + path);
  if (H5Dwrite(ds.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw IOError(fileName, "writing " + path + " failed");
}

inline void writeStringAttribute(hid_t file, const std::string& object, const std::string& name, const std::string& value) {
  Handle obj(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.valid()) return;
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), value.size() + 1);
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  Handle at(H5Acreate2(obj.get(), name.c_str(), type.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (at.valid()) H5Awrite(at.get(), type.get(), value.c_str());
}

inline void makeGroup(hid_t file, const std::string& path) {
  if (exists(file, path)) return;
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle g(H5Gcreate2(file, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
}

}  // namespace detail

/// Names of the groups in a file that hold a statismo model (`""` for a model at the root, else
/// e.g. `shape`, `color`, `expression`).
inline std::vector<std::string> statismoGroups(const std::string& path) {
  detail::QuietErrors quiet;
  detail::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) throw IOError(path, "cannot open as HDF5");
  std::vector<std::string> out;
  if (detail::exists(f.get(), "/model/mean")) out.push_back("");
  H5G_info_t info;
  if (H5Gget_info_by_name(f.get(), "/", &info, H5P_DEFAULT) < 0) return out;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[512];
    const ssize_t len = H5Lget_name_by_idx(f.get(), "/", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    if (len <= 0 || len >= ssize_t(sizeof name)) continue;
    if (detail::exists(f.get(), "/" + std::string(name) + "/model/mean")) out.emplace_back(name);
  }
  return out;
}

/// Reads the statismo model under `group` ("" = root). Version 0.8 files (basis stored as
/// U * diag(sqrt(variance))) are converted to an orthonormal basis; files without a version group
/// are classified by testing whether the stored basis columns are orthonormal. Throws IOError,
/// ParseError (missing or inconsistent datasets) or InvalidArgument (non-positive variances).
template <class Scalar = double>
StatismoModel<Scalar> readStatismoModel(const std::string& path, const std::string& group = "") {
  using namespace detail;
  QuietErrors quiet;
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) throw IOError(path, "cannot open as HDF5");
  if (!exists(f.get(), join(group, "model/mean"))) {
    std::string have;
    try {
      for (const auto& g : statismoGroups(path)) have += (have.empty() ? "" : ", ") + (g.empty() ? std::string("/") : g);
    } catch (const Error&) {
    }
    throw ParseError(path, -1, -1, "no statismo model under group '" + group + "'" +
                                       (have.empty() ? std::string(" (no model found in the file)") : " (models: " + have + ")"));
  }
  std::vector<hsize_t> dm, db, dv, dn;
  const std::vector<double> mean = readDoubles(f.get(), join(group, "model/mean"), path, dm);
  const std::vector<double> basis = readDoubles(f.get(), join(group, "model/pcaBasis"), path, db);
  const std::vector<double> var = readDoubles(f.get(), join(group, "model/pcaVariance"), path, dv);
  double noise = 0;
  if (exists(f.get(), join(group, "model/noiseVariance"))) {
    const std::vector<double> nv = readDoubles(f.get(), join(group, "model/noiseVariance"), path, dn);
    if (nv.size() != 1) throw ParseError(path, -1, -1, join(group, "model/noiseVariance") + ": expected one value");
    noise = nv[0];
  }
  const std::size_t n = mean.size();
  if (db.size() != 2) throw ParseError(path, -1, -1, join(group, "model/pcaBasis") + ": expected a 2-D dataset");
  const std::size_t k = std::size_t(db[1]);
  if (std::size_t(db[0]) != n)
    throw ParseError(path, -1, -1, join(group, "model/pcaBasis") + " has " + std::to_string(db[0]) +
                                       " rows, model/mean has " + std::to_string(n) + " entries");
  if (var.size() != k)
    throw ParseError(path, -1, -1, join(group, "model/pcaVariance") + " has " + std::to_string(var.size()) +
                                       " entries, pcaBasis has " + std::to_string(k) + " columns");
  for (std::size_t i = 0; i < k; ++i)
    if (!(var[i] > 0) || !std::isfinite(var[i]))
      throw InvalidArgument(path + ": " + join(group, "model/pcaVariance") + "[" + std::to_string(i) + "] = " +
                            std::to_string(var[i]) + " is not a positive variance");

  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> B(basis.data(), Eigen::Index(n),
                                                                                             Eigen::Index(k));
  Eigen::MatrixXd U = B;
  // Version: group-level first, then the file root.
  int major = -1, minor = -1;
  for (const std::string& vg : {join(group, "version"), std::string("/version")}) {
    if (exists(f.get(), vg + "/majorVersion") && exists(f.get(), vg + "/minorVersion")) {
      std::vector<hsize_t> d;
      major = int(readInts(f.get(), vg + "/majorVersion", path, d).at(0));
      minor = int(readInts(f.get(), vg + "/minorVersion", path, d).at(0));
      break;
    }
  }
  bool scaled;
  if (major == 0 && minor == 8) {
    scaled = true;
  } else if (major >= 0 && !(major == 0 && minor < 8)) {
    scaled = false;
  } else {
    // No version: orthonormal columns mean 0.9 layout, columns of norm sqrt(variance) mean 0.8.
    double err1 = 0, errS = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const double nn = U.col(Eigen::Index(i)).norm();
      err1 = std::max(err1, std::abs(nn - 1.0));
      errS = std::max(errS, std::abs(nn - std::sqrt(var[i])) / std::sqrt(var[i]));
    }
    scaled = errS < err1;
  }
  if (scaled)
    for (std::size_t i = 0; i < k; ++i) U.col(Eigen::Index(i)) /= std::sqrt(var[i]);

  StatismoModel<Scalar> out;
  Eigen::VectorXd mu = Eigen::Map<const Eigen::VectorXd>(mean.data(), Eigen::Index(n));
  Eigen::VectorXd sd = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(k));
  for (std::size_t i = 0; i < k; ++i) sd(Eigen::Index(i)) = std::sqrt(var[i]);
  out.model = PCAModel<double>(mu, U, sd, noise).template cast<Scalar>();

  const std::string pts = join(group, "representer/points"), cells = join(group, "representer/cells");
  if (exists(f.get(), pts)) {
    std::vector<hsize_t> d;
    const std::vector<double> p = readDoubles(f.get(), pts, path, d);
    if (d.size() != 2 || d[0] != 3) throw ParseError(path, -1, -1, pts + ": expected a 3 x #V dataset");
    out.points.resize(Eigen::Index(d[1]), 3);
    for (hsize_t j = 0; j < d[1]; ++j)
      for (int c = 0; c < 3; ++c) out.points(Eigen::Index(j), c) = Scalar(p[std::size_t(c) * d[1] + j]);
    if (exists(f.get(), cells)) {
      const std::vector<long long> t = readInts(f.get(), cells, path, d);
      if (d.size() != 2 || d[0] != 3) throw ParseError(path, -1, -1, cells + ": expected a 3 x #F dataset");
      out.cells.resize(Eigen::Index(d[1]), 3);
      for (hsize_t j = 0; j < d[1]; ++j)
        for (int c = 0; c < 3; ++c) {
          const long long v = t[std::size_t(c) * d[1] + j];
          if (v < 0 || v >= out.points.rows())
            throw ParseError(path, -1, -1, cells + ": cell " + std::to_string(j) + " references vertex " +
                                               std::to_string(v) + " of " + std::to_string(out.points.rows()));
          out.cells(Eigen::Index(j), c) = std::int32_t(v);
        }
    }
  }
  return out;
}

/// Writes `m` as a statismo 0.9 model under `group` ("" = root), with /version at the file root.
/// Without `append` the file is written to a temporary and renamed over `path` (atomic).
template <class Scalar>
void writeStatismoModel(const std::string& path, const StatismoModel<Scalar>& m, const std::string& group = "",
                        const StatismoWriteOptions& options = {}) {
  using namespace detail;
  QuietErrors quiet;
  const PCAModel<Scalar>& model = m.model;
  if (model.dimension() == 0) throw InvalidArgument("writeStatismoModel: the model is empty");
  if (!model.isOrthonormal()) throw InvalidArgument("writeStatismoModel: restricted (non-orthonormal) models cannot be saved");
  std::string target = path;
  int debrisSlot = -1;  // the temporary is listed for signal handlers (core/output_set.hpp)
  if (!options.append) {
    target = stagingName(path);
    debrisSlot = registerDebris('F', target);
  }
  struct Release {
    int slot;
    ~Release() { releaseDebris(slot); }
  } release{debrisSlot};
  {
    Handle f;
    if (options.append) {
      f = Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
      if (!f.valid()) f = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      if (f.valid() && exists(f.get(), join(group, "model")))
        throw InvalidArgument(path + ": group '" + group + "' already holds a model");
    } else {
      f = Handle(H5Fcreate(target.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    }
    if (!f.valid()) throw IOError(path, "cannot create HDF5 file");
    try {
      const hid_t ft = options.float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
      const std::size_t n = std::size_t(model.dimension()), k = std::size_t(model.numComponents());
      const Eigen::VectorXd mean = model.mean().template cast<double>();
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> B = model.basis().template cast<double>();
      const Eigen::VectorXd var = model.variance().template cast<double>();
      const double noise = double(model.noiseVariance());
      writeDataset(f.get(), join(group, "model/mean"), H5T_NATIVE_DOUBLE, ft, mean.data(), {hsize_t(n)}, path);
      writeDataset(f.get(), join(group, "model/pcaBasis"), H5T_NATIVE_DOUBLE, ft, B.data(), {hsize_t(n), hsize_t(k)}, path);
      writeDataset(f.get(), join(group, "model/pcaVariance"), H5T_NATIVE_DOUBLE, ft, var.data(), {hsize_t(k)}, path);
      writeDataset(f.get(), join(group, "model/noiseVariance"), H5T_NATIVE_DOUBLE, H5T_IEEE_F32LE, &noise, {}, path);
      makeGroup(f.get(), join(group, "representer"));
      writeStringAttribute(f.get(), join(group, "representer"), "name", "morphage");
      writeStringAttribute(f.get(), join(group, "representer"), "datasetType", m.points.rows() > 0 ? "POLYGON_MESH" : "VECTOR");
      if (m.points.rows() > 0) {
        if (m.points.rows() * 3 != model.dimension())
          throw InvalidArgument("writeStatismoModel: " + std::to_string(m.points.rows()) + " representer points for a " +
                                std::to_string(model.dimension()) + "-dimensional model");
        const Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> P = m.points.transpose().template cast<double>();
        writeDataset(f.get(), join(group, "representer/points"), H5T_NATIVE_DOUBLE, ft, P.data(),
                     {3, hsize_t(m.points.rows())}, path);
        if (m.cells.rows() > 0) {
          Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic, Eigen::RowMajor> C(3, m.cells.rows());
          for (Eigen::Index j = 0; j < m.cells.rows(); ++j)
            for (int c = 0; c < 3; ++c) {
              const std::int32_t v = m.cells(j, c);
              if (v < 0 || v >= m.points.rows())
                throw InvalidArgument("writeStatismoModel: cell " + std::to_string(j) + " references vertex " +
                                      std::to_string(v) + " of " + std::to_string(m.points.rows()));
              C(c, j) = std::uint32_t(v);
            }
          writeDataset(f.get(), join(group, "representer/cells"), H5T_NATIVE_UINT32, H5T_STD_U32LE, C.data(),
                       {3, hsize_t(m.cells.rows())}, path);
        }
      }
      if (!exists(f.get(), "/version/majorVersion")) {
        const int major = 0, minor = 9;
        writeDataset(f.get(), "/version/majorVersion", H5T_NATIVE_INT, H5T_STD_I32LE, &major, {}, path);
        writeDataset(f.get(), "/version/minorVersion", H5T_NATIVE_INT, H5T_STD_I32LE, &minor, {}, path);
      }
      if (H5Fflush(f.get(), H5F_SCOPE_GLOBAL) < 0) throw IOError(path, "flushing the HDF5 file failed");
    } catch (...) {
      f.reset();
      if (!options.append) std::remove(target.c_str());
      throw;
    }
  }
  if (options.append) return;
  CommitGuard renaming;
  if (std::rename(target.c_str(), path.c_str()) != 0) {
    std::remove(target.c_str());
    throw IOError(path, "cannot rename temporary file into place");
  }
}

}  // namespace morphage

#endif  // MORPHAGE_HAVE_HDF5
