// The command as a whole: exit codes, --quiet, refused absurd sizes, out-of-range options, outputs
// written as a unit, and the wrinkle glue (synth-curves, nested sample --ages).
#include <morphage/wrinkle/io/labeled_curves_json.hpp>

#include <chrono>
#include <filesystem>
#include <set>
#include <sys/wait.h>

#include "support/test_support.hpp"

namespace {

int exitCode(const std::string& cmd) {
  const int status = morphage_test::run(cmd);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string cliCmd(const std::string& args) { return "'" + morphage_test::cli() + "' " + args; }

}  // namespace

TEST_CASE("CLI: exit codes, unknown commands, --quiet", "[cli][exit]") {
  const std::string log = morphage_test::tmpPath("cli_exit.log");
  CHECK(exitCode(cliCmd("--help > /dev/null")) == 0);
  CHECK(exitCode(cliCmd("no-such-command 2> '" + log + "'")) == 2);
  CHECK(morphage_test::readTestFile(log).find("unknown command 'no-such-command'") != std::string::npos);
  CHECK(exitCode(cliCmd("pca build --no-such-flag 2> /dev/null")) == 2);
  CHECK(exitCode(cliCmd("info /nonexistent/file.obj 2> /dev/null")) == 1);
  // --quiet silences the summary line, not the errors.
  const std::string curves = morphage_test::tmpPath("cli_quiet_curves.json");
  REQUIRE(exitCode(cliCmd("wrinkles synth-curves --quiet --faces 3 --seed 1 --size 64 --out '" + curves + "' 2> '" + log + "'")) == 0);
  CHECK(morphage_test::readTestFile(log).empty());
  CHECK(exitCode(cliCmd("info --quiet /nonexistent/x.obj 2> '" + log + "'")) == 1);
  CHECK(morphage_test::readTestFile(log).find("error") != std::string::npos);
}

TEST_CASE("CLI: absurd sizes are refused at once, out-of-range options exit non-zero", "[cli][limits]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("cli_limits");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string pts = dir + "/pts.npy";
  morphage_test::writeTestFile(dir + "/mk.py", "import numpy as np, sys\nnp.save(sys.argv[1], np.array([[1.0, 2.0, 0.3]]))\n");
  if (!morphage_test::havePeer("python:numpy")) return;
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + dir + "/mk.py' '" + pts + "'") == 0);
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(exitCode(cliCmd("parzen --points '" + pts + "' --size 8192x8192x4 --sigma-s 5 --sigma-phi 2 --max-memory 1G --out '" + dir +
                        "/p.npy' 2> /dev/null")) == 1);
  CHECK(exitCode(cliCmd("bspline --points '" + pts + "' --size 30000x30000 --levels 12 --max-memory 1G --out '" + dir +
                        "/b.npy' 2> /dev/null")) == 1);
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5.0);
  CHECK_FALSE(fs::exists(dir + "/p.npy"));
  CHECK_FALSE(fs::exists(dir + "/b.npy"));
  // /dev/zero named like a mesh is refused, not read without end.
  fs::create_symlink("/dev/zero", dir + "/zero.obj");
  CHECK(exitCode(cliCmd("info '" + dir + "/zero.obj' 2> /dev/null")) == 1);
  // Ranges the help promises.
  CHECK(exitCode(cliCmd("pca build --samples '" + pts + "' --variance 0 --out-dir '" + dir + "/m' 2> /dev/null")) != 0);
  CHECK(exitCode(cliCmd("pca build --samples '" + pts + "' --variance nan --out-dir '" + dir + "/m' 2> /dev/null")) != 0);
  CHECK_FALSE(fs::exists(dir + "/m"));
}

TEST_CASE("CLI: wrinkles synth-curves, train, nested sample --ages; outputs as a unit", "[cli][wrinkle][nested]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("cli_nested");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string curves = dir + "/curves.json", model = dir + "/model", out = dir + "/nested.json";
  REQUIRE(exitCode(cliCmd("wrinkles synth-curves --faces 60 --seed 3 --size 128 --out '" + curves + "' 2>/dev/null")) == 0);
  CHECK(morphage::readJsonFile(curves).at("synthetic").asBool());
  REQUIRE(exitCode(cliCmd("wrinkles train --curves '" + curves + "' --size 128x128x12 --sigma-s 5 --sigma-phi 2 --out '" + model +
                          "' 2>/dev/null")) == 0);
  REQUIRE(exitCode(cliCmd("wrinkles sample --model '" + model + "' --ages 40,60,80 --seed 9 --out '" + out + "' --png '" + dir +
                          "/nested.png' 2>/dev/null")) == 0);
  const auto set = morphage::readLabeledCurves(out);
  REQUIRE(set.faces.size() == 3);
  std::set<std::string> previous;
  std::size_t lastCount = 0;
  for (const auto& f : set.faces) {
    std::set<std::string> ids;
    for (const auto& w : f.wrinkles) ids.insert(w.id);
    for (const auto& id : previous) CHECK(ids.count(id) == 1);  // present at every later age
    CHECK(f.wrinkles.size() >= lastCount);
    previous = ids;
    lastCount = f.wrinkles.size();
  }
  CHECK(fs::exists(dir + "/nested.png"));
  // --max-attempts 0 is out of range; an unwritable --png leaves the curves file unchanged.
  CHECK(exitCode(cliCmd("wrinkles sample --model '" + model + "' --age 50 --seed 1 --max-attempts 0 --out '" + dir +
                        "/x.json' 2>/dev/null")) != 0);
  const std::string before = morphage_test::readTestFile(out);
  CHECK(exitCode(cliCmd("wrinkles sample --model '" + model + "' --age 50 --seed 2 --out '" + out + "' --png '" + out +
                        "/p.png' 2>/dev/null")) != 0);  // a folder path under a regular file
  CHECK(morphage_test::readTestFile(out) == before);
  // train into an existing model directory replaces the model's files and leaves the user's.
  morphage_test::writeTestFile(model + "/notes.txt", "mine");
  REQUIRE(exitCode(cliCmd("wrinkles train --curves '" + curves + "' --size 128x128x12 --sigma-s 5 --sigma-phi 2 --out '" + model +
                          "' 2>/dev/null")) == 0);
  CHECK(morphage_test::readTestFile(model + "/notes.txt") == "mine");
}
