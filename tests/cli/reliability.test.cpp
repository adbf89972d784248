// Never lose the user's data (issue 27): an output that is, holds or lies inside an input is
// refused with exit 2 and the input stays byte for byte; a user's file in an output folder
// survives every command that writes a folder; a signal at any point of a long command leaves
// nothing of the run behind (exit 130), or the whole result when it came after the last write.
#include <morphage/core/atomic_file.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <thread>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include "support/test_support.hpp"

namespace {

namespace fs = std::filesystem;
using morphage_test::cli;
using morphage_test::python;
using morphage_test::run;
using morphage_test::tmpPath;

/// Every file under `dir` with its bytes (links not followed).
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const auto& e = *it;
    const auto st = e.symlink_status();
    files[e.path().lexically_relative(dir).string()] =
        fs::is_symlink(st) ? "<link>" : fs::is_regular_file(st) ? morphage::readFileBytes(e.path().string()) : "<dir>";
  }
  return files;
}

int reliabilityExit(const std::string& args) {
  const int status = run("'" + cli() + "' " + args + " >/dev/null 2>&1");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// What interruptAfter returns when the signal came before main installed the handler.
constexpr int kBeforeHandler = -130;

/// Starts `morphage args` in its own process, sends SIGINT after `delay`, returns the exit code.
int interruptAfter(const std::vector<std::string>& args, double delay) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string exe = cli();
    argv.push_back(&exe[0]);
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(&a[0]);
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 2);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  // Killed by the signal itself: it came before main installed the handler, so before anything
  // could be written; the caller checks that nothing was, as for exit 130.
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) return kBeforeHandler;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A small synthetic population and its aging model, made once for the file.
struct ReliabilityData {
  std::string root, pop, model;
};
const ReliabilityData& reliabilityData() {
  static const ReliabilityData d = [] {
    ReliabilityData r;
    r.root = morphage_test::freshTmpDir("cli_reliability");
    r.pop = r.root + "/pop";
    r.model = r.root + "/model";
    const std::string gen = std::string(MORPHAGE_SOURCE_DIR) + "/scripts/tools/make_population.py";
    REQUIRE(run("\"" + python() + "\" " + gen + " --out " + r.pop + " --faces 12 --seed 5 --texture-size 128 --quiet --morphage " +
                cli()) == 0);
    REQUIRE(run(cli() + " -q aging build-model --population " + r.pop + " --out-dir " + r.model + " --color-resolution 32") == 0);
    return r;
  }();
  return d;
}

}  // namespace

TEST_CASE("CLI: an output that is, holds or lies inside an input is refused and the input is unchanged", "[cli][reliability]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const auto& d = reliabilityData();
  const auto pop = snapshot(d.pop), model = snapshot(d.model);
  const std::string face = d.pop + "/demo_face.obj";
  // The population as its own output (the defect that deleted it), inside it, and holding it.
  CHECK(reliabilityExit("aging build-model --population " + d.pop + " --out-dir " + d.pop) == 2);
  CHECK(reliabilityExit("aging build-model --population " + d.pop + " --out-dir " + d.pop + "/model") == 2);
  CHECK(reliabilityExit("aging build-model --population " + d.pop + "/ --out-dir " + d.root) == 2);
  CHECK(reliabilityExit("age --model " + d.model + " --face " + face + " --to 50 --out-dir " + d.model) == 2);
  CHECK(reliabilityExit("age --model " + d.model + " --face " + face + " --to 50 --out-dir " + d.pop) == 2);
  CHECK(reliabilityExit("wrinkles appearance --curves " + d.pop + "/curves.json --data-dir " + d.pop + " --out-dir " + d.pop) == 2);
  CHECK(reliabilityExit("pca build --samples " + d.model + "/shape_coefficients.npy --out-dir " + d.model) == 2);
  CHECK(reliabilityExit("pca instance --model " + d.model + "/shape.h5 --group shape --coefficients " + d.model +
                        "/shape_coefficients.npy --template " + d.model + "/template.obj --out-dir " + d.model) == 2);
  CHECK(reliabilityExit("geometry-map --mesh " + face + " --size 32 --out-dir " + d.pop) == 2);
  CHECK(reliabilityExit("convert " + face + " " + face) == 2);
  CHECK(reliabilityExit("nicp --template " + face + " --target " + face + " --out " + face) == 2);
  // Through a symlink, and given as two outputs on one path.
  fs::remove(d.root + "/link");
  fs::create_directory_symlink(d.pop, d.root + "/link");
  CHECK(reliabilityExit("aging build-model --population " + d.pop + " --out-dir " + d.root + "/link") == 2);
  CHECK(reliabilityExit("nicp --template " + face + " --target " + face + " --out " + d.root + "/r.obj --report " + d.root +
                        "/r.obj") == 2);
  fs::remove(d.root + "/link");
  CHECK(snapshot(d.pop) == pop);
  CHECK(snapshot(d.model) == model);
  // pca instance --prefix stays inside its folder.
  CHECK(reliabilityExit("pca instance --model " + d.model + "/shape.h5 --group shape --coefficients " + d.model +
                        "/shape_coefficients.npy --template " + d.model + "/template.obj --prefix ../x_ --out-dir " + d.root +
                        "/inst") == 2);
  CHECK_FALSE(fs::exists(d.root + "/x_0000.obj"));
  CHECK_FALSE(fs::exists(d.root + "/inst"));
}

TEST_CASE("CLI: a user's file in an output folder survives every folder-writing command", "[cli][reliability]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const auto& d = reliabilityData();
  const std::string out = d.root + "/shared_out";
  fs::remove_all(out);
  fs::create_directories(out + "/sub");
  morphage_test::writeTestFile(out + "/notes.txt", "the user's notes");
  morphage_test::writeTestFile(out + "/sub/keep.bin", std::string(100, '\x01'));
  const std::vector<std::string> commands = {
      "aging build-model --population " + d.pop + " --out-dir " + out + " --color-resolution 16",
      "age --model " + d.model + " --face " + d.pop + "/demo_face.obj --size 64 --render-size 48 --to 50 --out-dir " + out,
      "wrinkles synth-data --faces 3 --size 64 --seed 2 --out-dir " + out,
      "pca build --samples " + d.model + "/shape_coefficients.npy --out-dir " + out,
      "pca instance --model " + d.model + "/shape.h5 --group shape --coefficients " + d.model + "/shape_coefficients.npy --template " +
          d.model + "/template.obj --out-dir " + out,
      "geometry-map --mesh " + d.model + "/template.obj --size 32 --out-dir " + out,
      "wrinkles train --curves " + d.pop + "/curves.json --size 128x128x6 --sigma-s 4 --sigma-phi 2 --out " + out,
  };
  for (const auto& c : commands) {
    INFO(c);
    CHECK(reliabilityExit(c) == 0);
    CHECK(morphage::readFileBytes(out + "/notes.txt") == "the user's notes");
    CHECK(morphage::readFileBytes(out + "/sub/keep.bin") == std::string(100, '\x01'));
    for (const auto& e : fs::recursive_directory_iterator(out))  // no staged leftovers
      CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  }
  // A failing run into a new folder leaves no folder behind.
  CHECK(reliabilityExit("age --model " + d.model + " --face " + d.root + "/missing.obj --to 50 --out-dir " + d.root + "/new/a/b") == 1);
  CHECK_FALSE(fs::exists(d.root + "/new"));
}

TEST_CASE("CLI: Ctrl-C at any point of a long command leaves nothing of the run", "[cli][reliability][signal]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const auto& d = reliabilityData();
  const std::string out = d.root + "/interrupted";
  struct Job {
    std::vector<std::string> args;
    std::string outDir;
  };
  const std::vector<Job> jobs = {
      {{"age", "--model", d.model, "--face", d.pop + "/demo_face.obj", "--texture", d.pop + "/demo_face.png", "--size", "256",
        "--render-size", "128", "--to", "45,60,75", "--out-dir", out + "/age"},
       out + "/age"},
      {{"wrinkles", "synth-data", "--faces", "12", "--size", "192", "--seed", "3", "--out-dir", out + "/pop/new"}, out + "/pop/new"},
      {{"aging", "build-model", "--population", d.pop, "--out-dir", out + "/model"}, out + "/model"},
  };
  for (const auto& job : jobs) {
    int handled = 0;  // interruptions the handler cleaned up after (the case under test)
    for (const double delay : {0.1, 0.25, 0.6, 1.5}) {
      INFO(job.args[0] << " interrupted after " << delay << " s");
      fs::remove_all(out);
      fs::create_directories(out);
      morphage_test::writeTestFile(out + "/user.txt", "mine");
      const int code = interruptAfter(job.args, delay);
      if (code == 130 || code == kBeforeHandler) {
        handled += code == 130;
        CHECK(snapshot(out) == std::map<std::string, std::string>{{"user.txt", "mine"}});
      } else {  // finished before the signal: the whole result, no debris
        CHECK(code == 0);
        CHECK(fs::is_directory(job.outDir));
        for (const auto& e : fs::recursive_directory_iterator(out))
          CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
      }
    }
    INFO(job.args[0] << ": " << handled << " interruptions cleaned up by the handler");
    CHECK(handled >= 1);  // else the test saw only finished runs and proved nothing
  }
}

TEST_CASE("CLI: exit codes as the README promises: paths the system refuses 1, bad option values 2", "[cli][reliability][exit]") {
  const std::string d = morphage_test::freshTmpDir("cli_exit_codes");
  fs::create_symlink(d + "/loop_b", d + "/loop_a");
  fs::create_symlink(d + "/loop_a", d + "/loop_b");
  morphage_test::writeTestFile(d + "/file.txt", "x");
  const std::string face = morphage_test::dataPath("canonical_face.obj");
  const std::string longName = d + "/" + std::string(300, 'n') + ".obj";
  // A symlink loop, an over-long name, a path under a regular file: as input and as output.
  for (const std::string& bad : {d + "/loop_a", longName, d + "/file.txt/x.obj"}) {
    INFO(bad.substr(0, 80));
    CHECK(reliabilityExit("info '" + bad + "'") == 1);
    CHECK(reliabilityExit("convert '" + bad + "' '" + d + "/out.obj'") == 1);
    CHECK(reliabilityExit("convert '" + face + "' '" + bad + "'") == 1);
    CHECK(reliabilityExit("geometry-map --mesh '" + face + "' --size 32 --out-dir '" + bad + "'") == 1);
    CHECK(reliabilityExit("wrinkles synth-data --faces 1 --size 32 --seed 1 --out-dir '" + bad + "/pop'") == 1);
  }
  // A missing input named by an option: 1.
  CHECK(reliabilityExit("pca build --samples '" + d + "/missing.npy' --out-dir '" + d + "/m'") == 1);
  CHECK(reliabilityExit("pca project --model '" + d + "/missing' --samples '" + d + "/missing.npy' --out '" + d + "/a.npy'") == 1);
  // Malformed and out-of-range option values: 2.
  for (const std::string& args :
       {"geometry-map --mesh '" + face + "' --size 0 --out-dir '" + d + "/g'", "wrinkles synth-data --faces 1 --size 0 --seed 1 --out-dir '" + d + "/p'",
        "wrinkles synth-curves --faces 0 --out '" + d + "/c.json'", "--max-memory 10Q info '" + face + "'",
        "--max-memory -1G info '" + face + "'", "render --mesh '" + face + "' --size 64x64 --supersample 9 --out '" + d + "/r.png'",
        "age --model '" + d + "' --face '" + face + "' --to nan --out-dir '" + d + "/a'",
        "age --model '" + d + "' --face '" + face + "' --to 40,40 --out-dir '" + d + "/a'",
        "pca build --samples '" + d + "/x.npy' --variance 2 --out-dir '" + d + "/m'",
        "nicp --template '" + face + "' --target '" + face + "' --max-iterations 0 --out '" + d + "/n.obj'",
        "quilt --input '" + face + "' --size 64x64 --patch 0 --out '" + d + "/q.png'",
        "uv --mesh '" + face + "' --picture-size 2 --out '" + d + "/u.obj'"}) {
    INFO(args);
    CHECK(reliabilityExit(args) == 2);
  }
  CHECK(snapshot(d).size() == 3);  // nothing was written
}

TEST_CASE("CLI: --max-memory refuses from sizes known before decoding, within a second", "[cli][reliability][memory]") {
  const std::string d = morphage_test::freshTmpDir("cli_max_memory");
  // A PNG whose header says 16000 x 16000 RGB (the pixel data is never reached).
  morphage_test::writeTestFile(d + "/mk.py",
                               "import struct, zlib, sys\n"
                               "def chunk(t, b):\n"
                               "    return struct.pack('>I', len(b)) + t + b + struct.pack('>I', zlib.crc32(t + b) & 0xffffffff)\n"
                               "ihdr = struct.pack('>IIBBBBB', 16000, 16000, 8, 2, 0, 0, 0)\n"
                               "data = zlib.compress(b'\\x00' * (1 + 3 * 16000) * 4)\n"
                               "open(sys.argv[1], 'wb').write(b'\\x89PNG\\r\\n\\x1a\\n' + chunk(b'IHDR', ihdr) + chunk(b'IDAT', data) + chunk(b'IEND', b''))\n");
  REQUIRE(run("\"" + python() + "\" '" + d + "/mk.py' '" + d + "/huge.png'") == 0);
  const auto timed = [&](const std::string& args) {
    const auto t0 = std::chrono::steady_clock::now();
    const int code = reliabilityExit(args);
    CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 1.0);
    return code;
  };
  CHECK(timed("--max-memory 10M detail-transfer --source '" + d + "/huge.png' --target '" + d + "/huge.png' --sigma 2 --out '" + d + "/o.png'") == 1);
  CHECK(timed("--max-memory 10M quilt --input '" + d + "/huge.png' --size 64x64 --out '" + d + "/q.png'") == 1);
  CHECK(timed("--max-memory 10M wrinkles detect --image '" + d + "/huge.png' --no-prior --out '" + d + "/c.json'") == 1);
  CHECK(timed("--max-memory 10M wrinkles render --model '" + d + "/no_model' --grid 2 --size 8000 --age 60 --seed 1 --out-dir '" + d + "/r'") == 1);
  CHECK(timed("--max-memory 10M wrinkles synth-data --faces 2 --size 8000 --seed 1 --out-dir '" + d + "/s'") == 1);
  CHECK(timed("--max-memory 10M uv --mesh '" + morphage_test::dataPath("canonical_face.obj") + "' --picture '" + d +
              "/u.png' --picture-size 8000 --out '" + d + "/u.obj'") == 1);
  CHECK(snapshot(d).size() == 2);
}
