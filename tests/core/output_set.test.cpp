// Outputs as a unit (core/output_set.hpp): files staged beside their destinations and renamed
// into place at commit; nothing else in an output folder is touched; a discarded set (a failure,
// a cancellation) removes only its own files and the folders it created; a signal handler can
// remove the debris of an interrupted job. readFileBytes reads only regular files.
#include <morphage/core/atomic_file.hpp>
#include <morphage/core/output_set.hpp>
#include <morphage/core/parallel_for.hpp>

#include <csignal>
#include <filesystem>
#include <set>
#include <sys/wait.h>
#include <unistd.h>

#include "support/test_support.hpp"

namespace {

std::set<std::string> listTree(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    names.insert(std::filesystem::relative(e.path(), dir).string());
  return names;
}

}  // namespace

TEST_CASE("OutputSet: all files or none, other files untouched; readFileBytes refuses folders and devices", "[core][output]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::freshTmpDir("output_set");
  morphage_test::writeTestFile(dir + "/a.txt", "old a");
  morphage_test::writeTestFile(dir + "/b.txt", "old b");
  morphage_test::writeTestFile(dir + "/user.txt", "the user's own file");

  morphage::OutputSet ok;
  ok.addBytes(dir + "/a.txt", "new a");
  ok.add(dir + "/b.txt", [](std::ostream& o) { o << "new b"; });
  CHECK_THROWS_AS(ok.addBytes(dir + "/a.txt", "twice"), morphage::InvalidArgument);
  ok.commit();
  CHECK(morphage::readFileBytes(dir + "/a.txt") == "new a");
  CHECK(morphage::readFileBytes(dir + "/b.txt") == "new b");
  CHECK(morphage::readFileBytes(dir + "/user.txt") == "the user's own file");

  // A writer that throws: nothing changes, no temporaries stay, the folders it made are gone.
  morphage::OutputSet bad;
  bad.addBytes(dir + "/a.txt", "newer a");
  bad.addBytes(dir + "/new/deeper/c.txt", "c");
  bad.add(dir + "/b.txt", [](std::ostream&) { throw morphage::IOError("b", "simulated failure"); });
  CHECK_THROWS_AS(bad.commit(), morphage::IOError);
  CHECK(listTree(dir) == std::set<std::string>{"a.txt", "b.txt", "user.txt"});
  CHECK(morphage::readFileBytes(dir + "/a.txt") == "new a");
  // A target under a regular file is refused before anything is written.
  morphage::OutputSet underFile;
  underFile.addBytes(dir + "/a.txt", "newer a");
  underFile.addBytes(dir + "/user.txt/c.txt", "c");
  CHECK_THROWS_AS(underFile.commit(), morphage::IOError);
  CHECK(listTree(dir) == std::set<std::string>{"a.txt", "b.txt", "user.txt"});
  CHECK_THROWS_AS(morphage::OutputSet::checkWritable(dir), morphage::IOError);  // a folder
  CHECK_THROWS_AS(morphage::OutputSet::checkWritable(dir + "/user.txt/x"), morphage::IOError);
  CHECK_NOTHROW(morphage::OutputSet::checkWritable(dir + "/not/yet/made/x"));

  CHECK_THROWS_AS(morphage::readFileBytes(dir), morphage::IOError);
  CHECK_THROWS_AS(morphage::readFileBytes("/dev/zero"), morphage::IOError);
  CHECK_THROWS_AS(morphage::readFileBytes(dir + "/missing"), morphage::IOError);
}

TEST_CASE("OutputSet::stage writes now, renames at commit, cleans up when not committed", "[core][output]") {
  const std::string dir = morphage_test::freshTmpDir("output_stage");
  const auto entries = [&] { return listTree(dir).size(); };
  morphage_test::writeTestFile(dir + "/keep.txt", "old");
  {  // staged from several threads, then abandoned: the temporaries and made folders go
    morphage::OutputSet abandoned;
    morphage::parallel_for(0, 16, [&](int i) { abandoned.stage(dir + "/f" + std::to_string(i), std::string(1000, char('a' + i))); });
    abandoned.stage(dir + "/keep.txt", "new");
    abandoned.stage(dir + "/made/here/x", "x");
    CHECK(entries() == 21);  // 18 temporaries and two folders beside keep.txt
    CHECK_THROWS_AS(abandoned.stage(dir + "/f3", "twice"), morphage::InvalidArgument);
    CHECK_THROWS_AS(abandoned.stage(dir + "/keep.txt/x", "x"), morphage::IOError);
    CHECK(abandoned.size() == 18);  // the failed ones are not queued
  }
  CHECK(listTree(dir) == std::set<std::string>{"keep.txt"});
  CHECK(morphage::readFileBytes(dir + "/keep.txt") == "old");
  {  // staged and queued files commit together
    morphage::OutputSet set;
    morphage::parallel_for(0, 8, [&](int i) { set.stage(dir + "/f" + std::to_string(i), std::string(100, char('a' + i))); });
    set.addBytes(dir + "/keep.txt", "new");
    set.commit();
  }
  CHECK(entries() == 9);
  CHECK(morphage::readFileBytes(dir + "/f5") == std::string(100, 'f'));
  CHECK(morphage::readFileBytes(dir + "/keep.txt") == "new");
  {  // a failing queued writer takes the staged ones down with it
    morphage::OutputSet set;
    set.stage(dir + "/f0", "changed");
    set.add(dir + "/g", [](std::ostream&) { throw morphage::IOError("g", "simulated failure"); });
    CHECK_THROWS_AS(set.commit(), morphage::IOError);
  }
  CHECK(entries() == 9);
  CHECK(morphage::readFileBytes(dir + "/f0") == std::string(100, 'a'));
}

TEST_CASE("OutputSet::stageDirectory merges a folder file by file and never removes a user's file", "[core][output]") {
  namespace fs = std::filesystem;
  const std::string root = morphage_test::freshTmpDir("output_dir");
  const std::string dir = root + "/model";
  morphage::writeDirectoryFiles(dir, [](const std::string& d) {
    morphage_test::writeTestFile(d + "/one", "1");
    fs::create_directories(d + "/sub");
    morphage_test::writeTestFile(d + "/sub/two", "2");
  });
  CHECK(listTree(root) == std::set<std::string>{"model", "model/one", "model/sub", "model/sub/two"});
  // The user keeps files in the folder (their population, notes): a second write replaces only
  // its own names.
  morphage_test::writeTestFile(dir + "/population.json", "{\"faces\": []}");
  morphage_test::writeTestFile(dir + "/sub/notes.txt", "mine");
  morphage::writeDirectoryFiles(dir, [](const std::string& d) { morphage_test::writeTestFile(d + "/one", "new"); });
  CHECK(morphage::readFileBytes(dir + "/one") == "new");
  CHECK(morphage::readFileBytes(dir + "/population.json") == "{\"faces\": []}");
  CHECK(morphage::readFileBytes(dir + "/sub/notes.txt") == "mine");
  CHECK(morphage::readFileBytes(dir + "/sub/two") == "2");
  // A writer failing half-way changes nothing and leaves no staging folder.
  const auto before = listTree(root);
  CHECK_THROWS_AS(morphage::writeDirectoryFiles(dir,
                                                [](const std::string& d) {
                                                  morphage_test::writeTestFile(d + "/one", "3");
                                                  throw morphage::NumericalError("failed half-way");
                                                }),
                  morphage::NumericalError);
  CHECK(listTree(root) == before);
  CHECK(morphage::readFileBytes(dir + "/one") == "new");
  // An output file whose destination is a folder: refused before any rename.
  fs::create_directories(dir + "/blocked");
  CHECK_THROWS_AS(morphage::writeDirectoryFiles(dir,
                                                [](const std::string& d) {
                                                  morphage_test::writeTestFile(d + "/one", "4");
                                                  morphage_test::writeTestFile(d + "/blocked", "x");
                                                }),
                  morphage::IOError);
  CHECK(morphage::readFileBytes(dir + "/one") == "new");
  fs::remove(dir + "/blocked");
  // A new folder under a missing parent: made, and removed again when the write fails.
  CHECK_THROWS_AS(morphage::writeDirectoryFiles(root + "/a/b/c", [](const std::string&) { throw morphage::IOError("x", "fail"); }),
                  morphage::IOError);
  CHECK_FALSE(fs::exists(root + "/a"));
  morphage_test::writeTestFile(root + "/file", "x");
  CHECK_THROWS_AS(morphage::writeDirectoryFiles(root + "/file", [](const std::string&) {}), morphage::IOError);
  CHECK(morphage::readFileBytes(root + "/file") == "x");
}

TEST_CASE("removeOutputDebrisFromSignalHandler leaves nothing of an interrupted job", "[core][output][signal]") {
  namespace fs = std::filesystem;
  const std::string root = morphage_test::freshTmpDir("output_signal");
  morphage_test::writeTestFile(root + "/user.txt", "mine");
  // The child stages files, a staging folder with a nested model and new folders, then receives
  // SIGINT in the middle of its work; its handler is the one the morphage command installs.
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::signal(SIGINT, [](int sig) {
      morphage::removeOutputDebrisFromSignalHandler(sig);
      ::_exit(130);
    });
    morphage::OutputSet out;
    out.stage(root + "/user.txt", "overwritten?");
    out.stage(root + "/new/folder/a.bin", std::string(5000, 'a'));
    out.stageDirectory(root + "/model", [&](const std::string& d) {
      morphage_test::writeTestFile(d + "/mean.npy", "m");
      fs::create_directories(d + "/svr/deep");
      morphage_test::writeTestFile(d + "/svr/deep/age.svm", "s");
      morphage::writeDirectoryFiles(d + "/wrinkles", [](const std::string& w) { morphage_test::writeTestFile(w + "/meta.json", "{}"); });
      std::raise(SIGINT);
    });
    ::_exit(0);  // not reached
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  CHECK(listTree(root) == std::set<std::string>{"user.txt"});
  CHECK(morphage::readFileBytes(root + "/user.txt") == "mine");

  // While renames are in progress the handler declines (the job completes, its outputs whole).
  {
    morphage::detail::CommitGuard guard;
    CHECK_FALSE(morphage::removeOutputDebrisFromSignalHandler(SIGINT));
    CHECK(morphage::outputSignalDeferred() == SIGINT);
    morphage::detail::outputDebris.deferredSignal.store(0);  // so the guard raises nothing
  }
}
