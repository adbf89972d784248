/// \file atomic_file.hpp
/// Atomic file writing: data goes to a temporary next to the target, which is renamed over the
/// target only when everything was written and flushed. A failed or interrupted write never
/// leaves a half-written file under the target's name. Directories of several files (model
/// directories) are written the same way as a unit: into a temporary sibling folder, swapped in
/// only when every file is there.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "morphage/core/error.hpp"

namespace morphage {

/// Calls `write(stream)` on a temporary file and renames it to `path` on success. Any exception
/// from `write` removes the temporary and propagates; stream failures throw IOError.
inline void writeAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                            bool binary = true) {
  // A unique suffix so concurrent writers of different targets in one folder never collide.
  std::random_device rd;
  const std::string tmp = path + ".tmp" + std::to_string(rd() % 1000000u);
  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IOError(path, "cannot create temporary file " + tmp + ": " + std::strerror(errno));
    try {
      write(out);
      out.flush();
      if (!out) throw IOError(path, "write failed (disk full?)");
    } catch (...) {
      out.close();
      std::remove(tmp.c_str());
      throw;
    }
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw IOError(path, "closing the temporary file failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(tmp.c_str());
    throw IOError(path, "cannot rename temporary file into place: " + reason);
  }
}

/// Reads a whole file into a string; throws IOError when it cannot.
inline std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path, std::string("cannot open for reading: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IOError(path, "cannot determine file size");
  std::string bytes(std::size_t(size), '\0');
  in.seekg(0, std::ios::beg);
  if (size > 0 && !in.read(&bytes[0], size)) throw IOError(path, "read failed");
  return bytes;
}

/// Writes a whole directory as a unit: `write(tmp)` fills a fresh temporary folder next to
/// `dir`; on success the folder replaces `dir` (an existing `dir` is moved aside first and
/// removed after the swap), so `dir` holds either all of the old files or all of the new ones,
/// never a mix. Any exception from `write` removes the temporary folder and propagates; a
/// non-directory at `dir` is refused before `write` runs. IOError carries the OS reason.
inline void writeDirectoryAtomically(const std::string& dir, const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target = fs::path(dir).lexically_normal();
  if (target.empty() || target.filename().empty() || target.filename() == "." || target.filename() == "..")
    throw IOError(dir, "not a usable directory name");
  if (fs::exists(target, ec) && !fs::is_directory(target, ec)) throw IOError(dir, "exists and is not a directory");
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) throw IOError(dir, "cannot create the parent folder: " + ec.message());
  }
  std::random_device rd;
  const std::string suffix = std::to_string(rd() % 1000000u);
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp" + suffix);
  const fs::path old = parent / ("." + target.filename().string() + ".old" + suffix);
  fs::create_directory(tmp, ec);
  if (ec) throw IOError(dir, "cannot create temporary folder " + tmp.string() + ": " + ec.message());
  try {
    write(tmp.string());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  const bool hadOld = fs::exists(target, ec);
  if (hadOld) {
    fs::rename(target, old, ec);
    if (ec) {
      std::error_code ignore;
      fs::remove_all(tmp, ignore);
      throw IOError(dir, "cannot move the existing folder aside: " + ec.message());
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    if (hadOld) fs::rename(old, target, ignore);
    fs::remove_all(tmp, ignore);
    throw IOError(dir, "cannot move the new folder into place: " + ec.message());
  }
  if (hadOld) fs::remove_all(old, ec);
}

}  // namespace morphage
