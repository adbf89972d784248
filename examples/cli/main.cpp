// The `morphage` command. Subcommands live in their own files and register themselves
// (command.hpp); this file only parses, dispatches and turns errors into exit codes:
//   0 success (and --help, --version)   1 bad input, bad file or failed computation (the message
//   says which)   2 bad command line (unknown command or option, missing or out-of-range value)
//   3 internal error (a bug: please report it)   130 cancelled (Ctrl-C through the progress bar)
#include <morphage/config.hpp>
#include <morphage/core/error.hpp>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <new>

#include <fcntl.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "command.hpp"
#include "common.hpp"

#if defined(MORPHAGE_USE_BLAS) && defined(__GNUC__)
// OpenBLAS (pthreads build) starts its worker threads when it loads, and they spin-yield for about
// 0.1 s waiting for work: the whole run of most morphage commands, on the cores our own threads
// need (measured: a third of the CPU time of `svr train`). Stop them; OpenBLAS starts them again
// at the first threaded BLAS call (pca build). Weak, so another BLAS simply lacks it.
extern "C" int blas_thread_shutdown_(void) __attribute__((weak));
#endif

int main(int argc, char** argv) {
#if defined(MORPHAGE_USE_BLAS) && defined(__GNUC__)
  if (blas_thread_shutdown_) blas_thread_shutdown_();
#endif
#if defined(__GLIBC__)
  // The jobs allocate and free images of tens to hundreds of MB at every stage. glibc maps each
  // large block afresh and unmaps it when freed, so every reuse page-faults anew (measured: 40 %
  // of `age` at 2048^2). Keep freed memory in the heap for the next stage instead.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
#endif
  CLI::App app{"morphage: statistical 3D face modeling and aging simulation"};
  app.set_version_flag("--version", std::string("morphage ") + morphage::versionString());
  app.require_subcommand(1);
  // --quiet anywhere on the line (commands without a --quiet of their own pass it up here): no
  // progress and no summary lines, but errors are still printed.
  bool quiet = false;
  app.add_flag("--quiet,-q", quiet, "no progress bars, warnings or summary lines (errors are still printed)");
  std::string maxMemory;
  app.add_option("--max-memory", maxMemory, "refuse jobs estimated to need more memory (e.g. 4G; default 75% of the RAM)");
  app.fallthrough();
  int savedStderr = -1;
  app.parse_complete_callback([&] {
    if (!maxMemory.empty()) morphage_cli::memoryBudget() = morphage_cli::parseMemorySize(maxMemory);
    if (!quiet) return;
    std::fflush(stderr);
    savedStderr = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, 2);
      ::close(null);
    }
  });
  auto restoreStderr = [&] {
    if (savedStderr >= 0) {
      std::fflush(stderr);
      ::dup2(savedStderr, 2);
      ::close(savedStderr);
      savedStderr = -1;
    }
  };
  for (const auto& setup : morphage_cli::commandRegistry()) setup(app);
  // An unknown first word is a typo of a command: say so (CLI11 would ask for "a subcommand").
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "morphage: unknown command '" << argv[1] << "' (commands: " << names << "; morphage --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    restoreStderr();
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const morphage::Cancelled& e) {
    restoreStderr();
    std::cerr << "\nmorphage: " << e.what() << "\n";
    return 130;
  } catch (const morphage::Error& e) {
    restoreStderr();
    std::cerr << "\nmorphage: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    restoreStderr();
    std::cerr << "\nmorphage: error: out of memory: the input or options ask for more memory than this machine has\n";
    return 1;
  } catch (const std::exception& e) {
    restoreStderr();
    std::cerr << "\nmorphage: internal error: " << e.what() << "\n";
    return 3;
  }
  restoreStderr();
  return 0;
}
