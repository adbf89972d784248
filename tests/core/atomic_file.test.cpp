// Atomic writing (core/atomic_file.hpp): single files, sets of files and whole directories are
// replaced as units; readFileBytes reads only regular files.
#include <morphage/core/atomic_file.hpp>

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
