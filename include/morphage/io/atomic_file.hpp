/// \file atomic_file.hpp
/// Atomic file writing: data goes to a temporary next to the target, which is renamed over the
/// target only when everything was written and flushed. A failed or interrupted write never
/// leaves a half-written file under the target's name.
#pragma once

#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "morphage/core/error.hpp"

namespace morphage {
namespace io {

/// Calls `write(stream)` on a temporary file and renames it to `path` on success. Any exception
/// from `write` removes the temporary and propagates; stream failures throw IOError.
inline void writeAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                            bool binary = true) {
  // A unique suffix so concurrent writers of different targets in one folder never collide.
  std::random_device rd;
  const std::string tmp = path + ".tmp" + std::to_string(rd() % 1000000u);
  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IOError(path, "cannot create temporary file " + tmp);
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
    std::remove(tmp.c_str());
    throw IOError(path, "cannot rename temporary file into place");
  }
}

/// Reads a whole file into a string; throws IOError when it cannot.
inline std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path, "cannot open for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IOError(path, "cannot determine file size");
  std::string bytes(std::size_t(size), '\0');
  in.seekg(0, std::ios::beg);
  if (size > 0 && !in.read(&bytes[0], size)) throw IOError(path, "read failed");
  return bytes;
}

}  // namespace io
}  // namespace morphage
