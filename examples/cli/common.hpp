// Helpers every subcommand shares: option parsing, files and folders (std::filesystem), and the
// CLI's own JSON files (reports, model metadata) through nlohmann::json. Library formats (meshes,
// NPY, landmarks, curves, wrinkle models) are read and written by the library's headers.
#pragma once

#include <morphage/core/atomic_file.hpp>
#include <morphage/core/error.hpp>
#include <morphage/core/memory_budget.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cctype>
#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace morphage_cli {

/// Parses "WxH" (parts = 2) or "WxHxA" (parts = 3) with positive integers; `flag` names the option.
inline std::vector<int> parseSize(const std::string& s, std::size_t parts, const std::string& flag) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, 'x')) {
    try {
      std::size_t used = 0;
      const int v = std::stoi(tok, &used);
      if (used != tok.size() || v < 1) throw std::invalid_argument(tok);
      out.push_back(v);
    } catch (const std::exception&) {
      throw morphage::InvalidArgument(flag + ": '" + s + "' is not a size (expected " +
                                      (parts == 3 ? "WxHxA" : "WxH") + " with positive integers)");
    }
  }
  if (out.size() != parts)
    throw morphage::InvalidArgument(flag + ": '" + s + "' has " + std::to_string(out.size()) + " parts, expected " +
                                    std::to_string(parts));
  return out;
}

/// The memory a command may plan to allocate (global --max-memory; default 75% of the RAM).
inline std::uint64_t& memoryBudget() {
  static std::uint64_t budget = morphage::defaultMemoryBudget();
  return budget;
}

/// Finite numbers separated by `sep` ("40,60,80", "-5:15:2"). A bad or empty token throws
/// InvalidArgument "<flag>: '<token>' is not a number (expected <expected>)".
inline std::vector<double> parseNumbers(const std::string& s, char sep, const std::string& flag, const std::string& expected) {
  std::vector<double> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t at = s.find(sep, pos);
    const std::string tok = s.substr(pos, at == std::string::npos ? std::string::npos : at - pos);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (tok.empty() || end != tok.c_str() + tok.size() || !std::isfinite(v))
      throw morphage::InvalidArgument(flag + ": '" + tok + "' is not a number (expected " + expected + ")");
    out.push_back(v);
    if (at == std::string::npos) break;
    pos = at + 1;
  }
  return out;
}

/// Parses "512M", "4G", "1.5G", "2T" or plain bytes for --max-memory.
inline std::uint64_t parseMemorySize(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  double mult = 1;
  const std::string unit = end ? std::string(end) : std::string();
  if (unit == "" || unit == "B") mult = 1;
  else if (unit == "K" || unit == "KiB" || unit == "k") mult = 1024.0;
  else if (unit == "M" || unit == "MiB") mult = 1024.0 * 1024;
  else if (unit == "G" || unit == "GiB") mult = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "TiB") mult = 1024.0 * 1024 * 1024 * 1024;
  else mult = -1;
  if (end == s.c_str() || mult < 0 || !(v > 0) || v * mult > 1.8e19)
    throw morphage::InvalidArgument("--max-memory: '" + s + "' is not a size (expected e.g. 512M, 4G or bytes)");
  return std::uint64_t(v * mult);
}

/// Refuses a job whose estimated allocation exceeds the budget (before allocating).
inline void requireMemory(double bytes, const std::string& what) { morphage::requireMemory(bytes, memoryBudget(), what); }

/// Lower-case extension with the dot (".obj"), or "" when the name has none.
inline std::string lowerExtension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

inline bool isDirectory(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec);
}

/// Creates `dir` (and its parents) unless it is a folder already; IOError with the OS reason.
inline void makeDirectory(const std::string& dir) {
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) return;
  if (std::filesystem::exists(dir, ec)) throw morphage::IOError(dir, "exists and is not a directory");
  if (!std::filesystem::create_directories(dir, ec) && !std::filesystem::is_directory(dir))
    throw morphage::IOError(dir, "cannot create directory: " + ec.message());
}

/// Reads a JSON file; syntax errors become ParseError with the byte offset.
inline nlohmann::json readJsonFile(const std::string& path) {
  try {
    return nlohmann::json::parse(morphage::readFileBytes(path));
  } catch (const nlohmann::json::parse_error& e) {
    throw morphage::ParseError(path, -1, std::int64_t(e.byte), std::string("invalid JSON: ") + e.what());
  }
}

/// Writes a JSON file atomically, indented by two spaces.
inline void writeJsonFile(const std::string& path, const nlohmann::json& j) {
  const std::string text = j.dump(2);
  morphage::writeAtomically(path, [&](std::ostream& o) { o << text << "\n"; });
}

}  // namespace morphage_cli
