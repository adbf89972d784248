/// \file atomic_file.hpp
/// Whole-file reading that refuses what could be read without end, and (from output_set.hpp)
/// atomic writing: writeAtomically() for one file, OutputSet for the files of a job.
#pragma once

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "morphage/core/error.hpp"
#include "morphage/core/output_set.hpp"

namespace morphage {

/// Throws IOError when `path` exists but is not a regular file (a folder, a device such as
/// /dev/zero, a FIFO): readers call it before reading, so nothing is read without end.
inline void requireRegularFile(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw IOError(path, std::filesystem::is_directory(st) ? "is a directory, expected a file" : "is not a regular file");
}

/// Reads a whole regular file into a string; throws IOError when it cannot (with the OS reason).
inline std::string readFileBytes(const std::string& path) {
  requireRegularFile(path);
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

}  // namespace morphage
