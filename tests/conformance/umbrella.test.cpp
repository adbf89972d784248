// The umbrella header includes every public header (scripts/tools/gen_umbrella.sh regenerates it).
#include <morphage/morphage.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include "support/test_support.hpp"

TEST_CASE("morphage.hpp includes every public header", "[conformance][umbrella]") {
  namespace fs = std::filesystem;
  const fs::path inc = fs::path(MORPHAGE_SOURCE_DIR) / "include";
  std::set<std::string> listed;
  std::ifstream umbrella(inc / "morphage" / "morphage.hpp");
  REQUIRE(umbrella);
  for (std::string line; std::getline(umbrella, line);)
    if (line.rfind("#include \"", 0) == 0) listed.insert(line.substr(10, line.size() - 11));
  std::size_t headers = 0;
  for (const auto& e : fs::recursive_directory_iterator(inc / "morphage")) {
    const std::string rel = fs::relative(e.path(), inc).generic_string();
    if (e.path().extension() != ".hpp" || rel.find("/detail/") != std::string::npos) continue;
    if (rel == "morphage/morphage.hpp" || rel.find("hdf5") != std::string::npos ||
        rel.find("bfm2009") != std::string::npos)
      continue;
    ++headers;
    INFO(rel << " is missing from morphage.hpp: run scripts/tools/gen_umbrella.sh");
    CHECK(listed.count(rel) == 1);
  }
  CHECK(listed.size() == headers);
}
