/// \file landmark_file.hpp
/// Landmark files for NonRigidICP: one landmark per line, `template_vertex_index x y z` (the
/// template vertex and the target point it must reach, in the target's units); `#` starts a
/// comment, blank lines are skipped. Example:
///
///     # nose tip, chin
///     4   0.012 0.031 0.104
///     152 0.010 -0.062 0.087
#pragma once

#include <Eigen/Core>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/number_text.hpp"
#include "morphage/registration/non_rigid_icp.hpp"

namespace morphage {

/// Parses landmark text (see the file comment). `numVertices` bounds the vertex indices; `name`
/// is used in messages. Throws ParseError naming the line for a malformed line, an index outside
/// 0..numVertices-1, a NaN or infinite coordinate, or a vertex given twice (one vertex cannot be
/// pulled to two targets).
inline std::vector<PointLandmark> parseLandmarks(const std::string& text, std::size_t numVertices,
                                                 const std::string& name = "<landmarks>") {
  std::vector<PointLandmark> out;
  std::map<long long, std::int64_t> seen;  // vertex -> line
  std::istringstream in(text);
  std::string line;
  std::int64_t lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ss(line);
    std::vector<std::string> tok;
    for (std::string t; ss >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    if (tok.size() != 4)
      throw ParseError::atLine(name, lineNo, "expected 'template_vertex_index x y z', got " + std::to_string(tok.size()) +
                                                 " fields");
    char* end = nullptr;
    errno = 0;
    const long long idx = std::strtoll(tok[0].c_str(), &end, 10);
    if (end == tok[0].c_str() || *end != '\0' || errno == ERANGE)
      throw ParseError::atLine(name, lineNo, "'" + tok[0] + "' is not a vertex index");
    if (idx < 0 || std::uint64_t(idx) >= numVertices)
      throw ParseError::atLine(name, lineNo, "vertex index " + std::to_string(idx) + " outside the template's 0.." +
                                                 std::to_string(static_cast<long long>(numVertices) - 1));
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      const std::string& t = tok[std::size_t(k + 1)];
      p(k) = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0')
        throw ParseError::atLine(name, lineNo, std::string("coordinate ") + "xyz"[k] + " '" + t + "' is not a number");
      if (!std::isfinite(p(k)))
        throw ParseError::atLine(name, lineNo, std::string("coordinate ") + "xyz"[k] + " is " + t + ", expected a finite number");
    }
    const auto dup = seen.find(idx);
    if (dup != seen.end())
      throw ParseError::atLine(name, lineNo, "vertex " + std::to_string(idx) + " already has a landmark (line " +
                                                 std::to_string(dup->second) + "); one vertex cannot have two targets");
    seen.emplace(idx, lineNo);
    out.push_back({std::int64_t(idx), p, 1.0});
  }
  return out;
}

/// Reads a landmark file (parseLandmarks on its contents; IOError when it cannot be read).
inline std::vector<PointLandmark> readLandmarks(const std::string& path, std::size_t numVertices) {
  return parseLandmarks(readFileBytes(path), numVertices, path);
}

/// Writes landmarks in the same format (exact round trip), atomically.
inline void writeLandmarks(const std::string& path, const std::vector<PointLandmark>& landmarks) {
  std::string s = "# template_vertex_index x y z\n";
  for (const auto& l : landmarks) {
    requireFinite(l.target, "writeLandmarks: target of vertex " + std::to_string(l.vertex));
    appendInteger(s, l.vertex);
    for (int k = 0; k < 3; ++k) {
      s += ' ';
      appendShortest(s, double(l.target(k)));
    }
    s += '\n';
  }
  writeAtomically(path, [&](std::ostream& o) { o << s; }, false);
}

}  // namespace morphage
