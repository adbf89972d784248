// The library conforms to its architecture (docs/architecture.md): modules sit on floors, a
// module includes only modules on lower floors (never a sibling on its own floor), no header
// reaches into another module's detail/, the module graph has no cycle, and its longest include
// chain is at most five modules, and no header is a mere forwarder (20 lines or fewer that only
// include another header). Scans every public header's #include lines.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

// Floor of every module folder. Mirrors the table in docs/architecture.md; change both together.
const std::map<std::string, int>& floors() {
  static const std::map<std::string, int> f{
      {"core", 0},     {"traits", 0},
      {"linalg", 1},   {"optim", 1},        {"geometry", 1}, {"image", 1},   {"adaptors", 1},
      {"io", 2},       {"model", 2},        {"learn", 2},
      {"fitting", 3},  {"registration", 3}, {"capture", 3},  {"wrinkle", 3}, {"render", 3},
      {"aging", 4},    {"synth", 4},
      // The model's file formats sit one floor above the model: they need io's NPY and JSON
      // (io and model share floor 2), and nothing below aging needs them.
      {"model/io", 3},
  };
  return f;
}

struct Include {
  std::string module;  // "io" for <morphage/io/obj.hpp>, "" for config.hpp or non-morphage
  bool detail = false; // the path goes through a detail/ folder
};

// "#include <morphage/io/detail/x.hpp>" -> {"io", true}; config.hpp and other files -> {"", false}.
/// The module of a path below include/morphage/: its folder, or "model/io" for the model's formats.
std::string moduleOf(const std::string& rel) {
  if (rel.rfind("model/io/", 0) == 0) return "model/io";
  return rel.substr(0, rel.find('/'));
}

Include parseInclude(const std::string& line) {
  std::size_t p = line.find_first_not_of(" \t");
  if (p == std::string::npos || line[p] != '#') return {};
  p = line.find_first_not_of(" \t", p + 1);
  if (p == std::string::npos || line.compare(p, 7, "include") != 0) return {};
  p = line.find_first_not_of(" \t", p + 7);
  if (p == std::string::npos || (line[p] != '<' && line[p] != '"')) return {};
  if (line.compare(p + 1, 9, "morphage/") != 0) return {};
  const std::size_t b = p + 10;
  const std::size_t e = line.find_first_of(">\"", b);
  if (e == std::string::npos) return {};
  const std::string path = line.substr(b, e - b);
  const std::size_t slash = path.find('/');
  if (slash == std::string::npos) return {};  // config.hpp, morphage.hpp
  return {moduleOf(path), path.find("/detail/") != std::string::npos};
}

/// A header of at most 20 lines whose only code is #include / #pragma lines: it forwards to
/// another header and draws a false arrow in the module graph.
bool isForwarder(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  int lines = 0, includes = 0, code = 0;
  while (std::getline(in, line)) {
    ++lines;
    const std::size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos || line.compare(b, 2, "//") == 0) continue;
    if (line.compare(b, 8, "#include") == 0) ++includes;
    else if (line.compare(b, 7, "#pragma") != 0 && line.compare(b, 3, "#if") != 0 && line.compare(b, 6, "#endif") != 0) ++code;
  }
  return lines <= 20 && includes > 0 && code == 0;
}

struct Graph {
  std::map<std::string, std::set<std::string>> edges;  // module -> modules it includes
  std::size_t headers = 0;
};

Graph scan(const fs::path& root, std::vector<std::string>& problems) {
  Graph g;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".hpp") continue;
    const std::string rel = fs::relative(entry.path(), root).generic_string();
    const auto slash = rel.find('/');
    if (slash == std::string::npos) continue;  // config.hpp, the umbrella morphage.hpp
    if (isForwarder(entry.path())) problems.push_back("morphage/" + rel + ": a forwarding header (it only includes another); include the real one");
    const std::string mod = moduleOf(rel);
    ++g.headers;
    g.edges[mod];
    if (!floors().count(mod)) problems.push_back("morphage/" + rel + ": folder '" + mod + "' has no floor in the table");
    std::ifstream in(entry.path());
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
      ++lineNo;
      const Include inc = parseInclude(line);
      if (inc.module.empty() || inc.module == mod) continue;
      const std::string where = "morphage/" + rel + ":" + std::to_string(lineNo) + " (module " + mod + ")";
      if (inc.detail) problems.push_back(where + " includes another module's detail/ header: " + line);
      g.edges[mod].insert(inc.module);
      const auto a = floors().find(mod), b = floors().find(inc.module);
      if (a != floors().end() && b != floors().end() && b->second >= a->second)
        problems.push_back(where + " includes module " + inc.module + " (floor " + std::to_string(b->second) +
                           "), which is not below floor " + std::to_string(a->second) +
                           " (docs/architecture.md#dependency-rule)");
    }
  }
  return g;
}

// Longest chain (in modules) starting at `m`; reports a cycle through `stack`.
int depth(const Graph& g, const std::string& m, std::map<std::string, int>& memo, std::vector<std::string>& stack,
          std::vector<std::string>& problems) {
  if (const auto it = memo.find(m); it != memo.end()) return it->second;
  if (std::find(stack.begin(), stack.end(), m) != stack.end()) {
    std::string cycle;
    for (const auto& s : stack) cycle += s + " -> ";
    problems.push_back("include cycle: " + cycle + m);
    return 0;
  }
  stack.push_back(m);
  int d = 1;
  if (const auto it = g.edges.find(m); it != g.edges.end())
    for (const auto& dep : it->second) d = std::max(d, 1 + depth(g, dep, memo, stack, problems));
  stack.pop_back();
  memo[m] = d;
  return d;
}

}  // namespace

TEST_CASE("architecture: floors, no detail/ across modules, no cycle, chains at most five modules",
          "[conformance][architecture]") {
  const fs::path root = fs::path(MORPHAGE_SOURCE_DIR) / "include" / "morphage";
  REQUIRE(fs::is_directory(root));
  std::vector<std::string> problems;
  const Graph g = scan(root, problems);
  CHECK(g.headers > 50);
  std::map<std::string, int> memo;
  int longest = 0;
  std::string deepest;
  for (const auto& [mod, deps] : g.edges) {
    std::vector<std::string> stack;
    const int d = depth(g, mod, memo, stack, problems);
    if (d > longest) longest = d, deepest = mod;
  }
  INFO("deepest module: " << deepest << " (" << longest << " modules)");
  CHECK(longest <= 5);
  for (const auto& p : problems) FAIL_CHECK(p);
}

TEST_CASE("architecture: the checker itself sees what it must", "[conformance][architecture]") {
  CHECK(parseInclude("#include <morphage/io/obj.hpp>").module == "io");
  CHECK(parseInclude("  #  include \"morphage/io/detail/text_scan.hpp\"").detail);
  CHECK(parseInclude("#include <morphage/config.hpp>").module.empty());
  CHECK(parseInclude("#include <Eigen/Core>").module.empty());
  CHECK(parseInclude("// #include <morphage/io/obj.hpp>").module.empty());
  // A two-module cycle is reported, and depth counts modules, not edges.
  Graph g;
  g.edges["a"] = {"b"};
  g.edges["b"] = {"a"};
  std::map<std::string, int> memo;
  std::vector<std::string> stack, problems;
  depth(g, "a", memo, stack, problems);
  CHECK(problems.size() == 1);
  Graph chain;
  chain.edges["x"] = {"y"};
  chain.edges["y"] = {};
  memo.clear();
  problems.clear();
  CHECK(depth(chain, "x", memo, stack, problems) == 2);
  CHECK(problems.empty());
}
