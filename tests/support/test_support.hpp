// Shared helpers for the test suite: data paths, temporary files, peers (numpy, svm-train, ...).
#pragma once

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <filesystem>
#include <sys/stat.h>

namespace morphage_test {

/// Committed small data (tests/data).
inline std::string dataPath(const std::string& name) { return std::string(MORPHAGE_TEST_DATA_DIR) + "/" + name; }

/// A fresh path in the build tree's scratch folder.
inline std::string tmpPath(const std::string& name) { return std::string(MORPHAGE_TEST_TMP_DIR) + "/" + name; }

/// tmpPath(name) emptied and created: a scratch folder of one's own for a test.
inline std::string freshTmpDir(const std::string& name) {
  const std::string dir = tmpPath(name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline bool fileExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

/// The Python interpreter CMake found (for numpy/h5py/scipy references).
/// Writes `s` to `path` as it is (binary); for building test inputs.
inline void writeTestFile(const std::string& path, const std::string& s) {
  std::ofstream o(path, std::ios::binary);
  o << s;
}
/// The whole content of `path` (empty if it cannot be read).
inline std::string readTestFile(const std::string& path) {
  std::ifstream i(path, std::ios::binary);
  std::stringstream ss;
  ss << i.rdbuf();
  return ss.str();
}

inline std::string python() { return MORPHAGE_PYTHON; }

/// Path of the built `morphage` command (tests drive it exactly as users and checkers do). Only
/// tests/cli uses it: test_cli alone depends on the command, module executables never run it.
inline std::string cli() { return MORPHAGE_CLI; }

/// Runs a shell command and returns its exit status.
inline int run(const std::string& cmd) { return std::system(cmd.c_str()); }

/// True when a peer tool (a command, or a python module as "python:numpy") is available.
/// When MORPHAGE_REQUIRE_PEERS=1 (set by CI) a missing peer fails the test instead of skipping,
/// so a comparison can never silently not happen.
inline bool havePeer(const std::string& peer) {
  bool ok;
  if (peer.rfind("python:", 0) == 0)
    ok = run("\"" + python() + "\" -c 'import " + peer.substr(7) + "' >/dev/null 2>&1") == 0;
  else
    ok = run("command -v " + peer + " >/dev/null 2>&1") == 0;
  if (!ok) {
    const char* req = std::getenv("MORPHAGE_REQUIRE_PEERS");
    if (req && std::string(req) == "1") FAIL("required peer missing: " << peer);
    WARN("peer " << peer << " not available; comparison skipped");
  }
  return ok;
}

}  // namespace morphage_test
