// Helpers every subcommand shares: option parsing, files and folders (std::filesystem), and
// building the CLI's reports with the library's JSON (io/json.hpp). Library formats (meshes, NPY,
// landmarks, curves, wrinkle models) are read and written by the library's headers.
#pragma once

#include <morphage/core/atomic_file.hpp>
#include <morphage/core/error.hpp>
#include <morphage/core/memory_budget.hpp>

#include <CLI/CLI.hpp>

#include <morphage/io/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cctype>
#include <initializer_list>
#include <limits>
#include <type_traits>
#include <utility>
#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace morphage_cli {

/// A missing, malformed or out-of-range option value: a bad command line, exit 2 (as CLI11's
/// own errors). Errors in the files the options name stay morphage::Error, exit 1.
class OptionError : public CLI::ValidationError {
public:
  explicit OptionError(const std::string& message) : CLI::ValidationError(message) {}
};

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
      throw morphage_cli::OptionError(flag + ": '" + s + "' is not a size (expected " +
                                      (parts == 3 ? "WxHxA" : "WxH") + " with positive integers)");
    }
  }
  if (out.size() != parts)
    throw morphage_cli::OptionError(flag + ": '" + s + "' has " + std::to_string(out.size()) + " parts, expected " +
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
      throw morphage_cli::OptionError(flag + ": '" + tok + "' is not a number (expected " + expected + ")");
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
    throw morphage_cli::OptionError("--max-memory: '" + s + "' is not a size (expected e.g. 512M, 4G or bytes)");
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

using Json = morphage::JsonValue;

/// A JSON number; null for NaN and infinity, which JSON cannot hold (a report says "unknown").
inline Json jsonNumber(double v) { return std::isfinite(v) ? Json(v) : Json(); }

namespace detail {
template <class T>
Json jsonItem(const T& v) {
  if constexpr (std::is_floating_point_v<T>) return jsonNumber(double(v));
  else return Json(v);
}
}  // namespace detail

/// An unsigned integer (a seed): exact, as a decimal string above INT64_MAX.
inline Json jsonUnsigned(std::uint64_t v) {
  return v <= std::uint64_t(std::numeric_limits<std::int64_t>::max()) ? Json(v) : Json(std::to_string(v));
}

/// A JSON array of the values of a container (numbers, strings, booleans or Json values).
template <class Range>
Json jsonArray(const Range& values) {
  Json a = Json::array();
  for (const auto& v : values) a.push_back(detail::jsonItem(v));
  return a;
}
inline Json jsonArray(std::initializer_list<double> values) { return jsonArray(std::vector<double>(values)); }

/// A JSON object from {"key", value} pairs, in order.
inline Json jsonObject(std::initializer_list<std::pair<std::string, Json>> members) {
  Json o = Json::object();
  for (const auto& m : members) o.set(m.first, m.second);
  return o;
}

/// The report text: indented by two spaces, with a final newline.
inline std::string jsonText(const Json& j) { return morphage::toJson(j, 2) + "\n"; }

}  // namespace morphage_cli
