// The library conforms to its architecture (docs/architecture.md): a module never includes a
// module above it. Scans every public header's #include lines.
#include <filesystem>
#include <fstream>
#include <map>
#include <cctype>
#include <set>
#include <string>

#include "support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

// Which modules each module may include (itself always). Mirrors the table in
// docs/architecture.md; change both together.
const std::map<std::string, std::set<std::string>>& allowedDependencies() {
  static const std::set<std::string> base{"config", "core"};
  static const std::set<std::string> l1{"config", "core", "traits", "adaptors", "geometry", "image"};
  static const auto with = [](std::set<std::string> s, std::initializer_list<const char*> more) {
    for (const char* m : more) s.insert(m);
    return s;
  };
  static const std::set<std::string> l2 = with(l1, {"io", "model", "learn", "fitting"});
  static const std::set<std::string> l3 = with(l2, {"registration", "capture", "wrinkle", "render"});
  static const std::map<std::string, std::set<std::string>> rules{
      {"config", {"config"}},
      {"core", base},
      {"traits", with(base, {"traits"})},
      {"image", with(base, {"traits", "image"})},
      {"geometry", with(base, {"traits", "adaptors", "geometry", "image"})},  // grids (distance transform) are images
      {"adaptors", l1},
      // io holds the model file formats too (statismo HDF5, BFM 2009 .mat return a PCAModel),
      // so model itself must not include io (that would be a cycle).
      {"io", with(l1, {"io", "model"})},
      {"model", with(l1, {"model"})},
      {"learn", with(l1, {"io", "learn"})},
      {"fitting", l2},
      {"registration", l3},
      {"capture", l3},
      {"wrinkle", l3},
      {"render", l3},
      {"aging", with(l3, {"aging"})},
  };
  return rules;
}

// "#include <morphage/io/obj.hpp>" -> "io", "#include \"morphage/config.hpp\"" -> "config", else "".
std::string includedModule(const std::string& line) {
  std::size_t p = line.find_first_not_of(" \t");
  if (p == std::string::npos || line[p] != '#') return "";
  p = line.find_first_not_of(" \t", p + 1);
  if (p == std::string::npos || line.compare(p, 7, "include") != 0) return "";
  p = line.find_first_not_of(" \t", p + 7);
  if (p == std::string::npos || (line[p] != '<' && line[p] != '"')) return "";
  if (line.compare(p + 1, 9, "morphage/") != 0) return "";
  std::size_t b = p + 10, e = b;
  while (e < line.size() && (std::islower(static_cast<unsigned char>(line[e])) || line[e] == '_')) ++e;
  if (e == b || e >= line.size() || (line[e] != '/' && line[e] != '.')) return "";
  return line.substr(b, e - b);
}

std::string moduleOf(const std::string& rel) {  // "io/detail/x.hpp" -> "io", "config.hpp" -> "config"
  const auto slash = rel.find('/');
  if (slash == std::string::npos) return rel.substr(0, rel.find('.'));
  return rel.substr(0, slash);
}

}  // namespace

TEST_CASE("architecture: no module includes a module above it", "[conformance][architecture]") {
  const fs::path root = fs::path(MORPHAGE_SOURCE_DIR) / "include" / "morphage";
  REQUIRE(fs::is_directory(root));
  const auto& rules = allowedDependencies();
  std::size_t headers = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".hpp") continue;
    const std::string rel = fs::relative(entry.path(), root).generic_string();
    const std::string mod = moduleOf(rel);
    if (mod == "morphage") continue;  // the umbrella header includes everything by design
    ++headers;
    INFO(rel);
    const auto rule = rules.find(mod);
    CHECK(rule != rules.end());  // a new top-level folder must be placed in the layering
    if (rule == rules.end()) continue;
    std::ifstream in(entry.path());
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
      ++lineNo;
      const std::string depModule = includedModule(line);
      if (depModule.empty()) continue;
      if (depModule == mod || rule->second.count(depModule)) continue;
      FAIL_CHECK("morphage/" << rel << ":" << lineNo << " (module " << mod << ") includes module " << depModule
                             << ", which is not below it (docs/architecture.md#dependency-rule)");
    }
  }
  CHECK(headers > 10);
}
