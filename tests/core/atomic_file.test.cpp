// Atomic writing (core/atomic_file.hpp): single files, sets of files and whole directories are
// replaced as units; readFileBytes reads only regular files.
#include <morphage/core/atomic_file.hpp>
#include <morphage/core/parallel_for.hpp>

#include <filesystem>

#include "support/test_support.hpp"

TEST_CASE("AtomicFileSet: all files or none; readFileBytes refuses folders and devices", "[core][atomic]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("atomic_set");
  fs::remove_all(dir);
  fs::create_directories(dir);
  morphage_test::writeTestFile(dir + "/a.txt", "old a");
  morphage_test::writeTestFile(dir + "/b.txt", "old b");

  morphage::AtomicFileSet ok;
  ok.addBytes(dir + "/a.txt", "new a");
  ok.add(dir + "/b.txt", [](std::ostream& o) { o << "new b"; });
  CHECK_THROWS_AS(ok.addBytes(dir + "/a.txt", "twice"), morphage::InvalidArgument);
  ok.commit();
  CHECK(morphage::readFileBytes(dir + "/a.txt") == "new a");
  CHECK(morphage::readFileBytes(dir + "/b.txt") == "new b");

  // A writer that throws, and a target in a missing folder: nothing changes, no temporaries stay.
  morphage::AtomicFileSet bad;
  bad.addBytes(dir + "/a.txt", "newer a");
  bad.add(dir + "/b.txt", [](std::ostream&) { throw morphage::IOError("b", "simulated failure"); });
  CHECK_THROWS_AS(bad.commit(), morphage::IOError);
  morphage::AtomicFileSet missing;
  missing.addBytes(dir + "/a.txt", "newer a");
  missing.addBytes(dir + "/no/such/folder/c.txt", "c");
  CHECK_THROWS_AS(missing.commit(), morphage::IOError);
  CHECK(morphage::readFileBytes(dir + "/a.txt") == "new a");
  CHECK(morphage::readFileBytes(dir + "/b.txt") == "new b");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 2);
  CHECK_THROWS_AS(morphage::AtomicFileSet::checkWritable(dir), morphage::IOError);  // a folder

  CHECK_THROWS_AS(morphage::readFileBytes(dir), morphage::IOError);
  CHECK_THROWS_AS(morphage::readFileBytes("/dev/zero"), morphage::IOError);
  CHECK_THROWS_AS(morphage::readFileBytes(dir + "/missing"), morphage::IOError);
}

TEST_CASE("AtomicFileSet::stage writes now, renames at commit, cleans up when not committed", "[core][atomic]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("atomic_stage");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto entries = [&] {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
    return n;
  };
  morphage_test::writeTestFile(dir + "/keep.txt", "old");
  {  // staged from several threads, then abandoned: the temporaries go, the old file stays
    morphage::AtomicFileSet abandoned;
    morphage::parallel_for(0, 16, [&](int i) { abandoned.stage(dir + "/f" + std::to_string(i), std::string(1000, char('a' + i))); });
    abandoned.stage(dir + "/keep.txt", "new");
    CHECK(entries() == 18);  // 17 temporaries beside keep.txt
    CHECK_THROWS_AS(abandoned.stage(dir + "/f3", "twice"), morphage::InvalidArgument);
    CHECK_THROWS_AS(abandoned.stage(dir + "/no/such/folder/x", "x"), morphage::IOError);
    CHECK(abandoned.size() == 17);  // the failed one is not queued
  }
  CHECK(entries() == 1);
  CHECK(morphage::readFileBytes(dir + "/keep.txt") == "old");
  {  // staged and queued files commit together
    morphage::AtomicFileSet set;
    morphage::parallel_for(0, 8, [&](int i) { set.stage(dir + "/f" + std::to_string(i), std::string(100, char('a' + i))); });
    set.addBytes(dir + "/keep.txt", "new");
    set.commit();
  }
  CHECK(entries() == 9);
  CHECK(morphage::readFileBytes(dir + "/f5") == std::string(100, 'f'));
  CHECK(morphage::readFileBytes(dir + "/keep.txt") == "new");
  {  // a failing queued writer takes the staged ones down with it
    morphage::AtomicFileSet set;
    set.stage(dir + "/f0", "changed");
    set.add(dir + "/g", [](std::ostream&) { throw morphage::IOError("g", "simulated failure"); });
    CHECK_THROWS_AS(set.commit(), morphage::IOError);
  }
  CHECK(entries() == 9);
  CHECK(morphage::readFileBytes(dir + "/f0") == std::string(100, 'a'));
}

TEST_CASE("writeDirectoryAtomically replaces a folder as a whole", "[core][atomic]") {
  namespace fs = std::filesystem;
  const std::string dir = morphage_test::tmpPath("atomic_dir/model");
  fs::remove_all(morphage_test::tmpPath("atomic_dir"));
  morphage::writeDirectoryAtomically(dir, [](const std::string& d) {
    morphage_test::writeTestFile(d + "/one", "1");
    morphage_test::writeTestFile(d + "/stale", "s");
  });
  CHECK(fs::exists(dir + "/stale"));
  morphage::writeDirectoryAtomically(dir, [](const std::string& d) { morphage_test::writeTestFile(d + "/one", "2"); });
  CHECK(morphage::readFileBytes(dir + "/one") == "2");
  CHECK_FALSE(fs::exists(dir + "/stale"));  // no mix of old and new
  CHECK_THROWS_AS(morphage::writeDirectoryAtomically(dir,
                                                     [](const std::string& d) {
                                                       morphage_test::writeTestFile(d + "/one", "3");
                                                       throw morphage::NumericalError("failed half-way");
                                                     }),
                  morphage::NumericalError);
  CHECK(morphage::readFileBytes(dir + "/one") == "2");
  std::size_t entries = 0;
  for (auto it = fs::directory_iterator(fs::path(dir).parent_path()); it != fs::directory_iterator(); ++it) ++entries;
  CHECK(entries == 1);
  morphage_test::writeTestFile(morphage_test::tmpPath("atomic_dir/file"), "x");
  CHECK_THROWS_AS(morphage::writeDirectoryAtomically(morphage_test::tmpPath("atomic_dir/file"), [](const std::string&) {}),
                  morphage::IOError);
}
