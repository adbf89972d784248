// The `morphage` command. Subcommands live in their own files and register themselves
// (command.hpp); this file only parses, dispatches and turns errors into exit codes:
//   0 success (and --help, --version)   1 bad input, bad file or failed computation (the message
//   says which)   2 bad command line (unknown command or option, missing or out-of-range value)
//   3 internal error (a bug: please report it)   130 cancelled (Ctrl-C; 128 + N for signal N)
// A signal removes whatever the interrupted run had staged or created (core/output_set.hpp)
// before the process exits, so nothing of the run remains.
#include <morphage/config.hpp>
#include <morphage/core/error.hpp>
#include <morphage/core/output_set.hpp>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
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
#include "input_output_guard.hpp"

namespace {

int cancelMessageFd = 2;  // stderr, or the saved one under --quiet

extern "C" void onCancelSignal(int sig) {
  if (!morphage::removeOutputDebrisFromSignalHandler(sig)) return;  // outputs being renamed: let them finish
  static const char msg[] = "\nmorphage: cancelled; nothing of this run was kept\n";
  const ssize_t ignored = ::write(cancelMessageFd, msg, sizeof msg - 1);
  (void)ignored;
  ::_exit(sig == SIGINT ? 130 : 128 + sig);
}

void installCancelHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = onCancelSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
}

}  // namespace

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
  installCancelHandlers();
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
    morphage_cli::refuseOutputsOverInputs(app);  // before anything is read or written
    if (!quiet) return;
    std::fflush(stderr);
    savedStderr = ::dup(2);
    cancelMessageFd = savedStderr;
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
      cancelMessageFd = 2;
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
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the system refuses (a symlink loop, a name too long, a path under a regular file):
    // bad input, named.
    restoreStderr();
    std::cerr << "\nmorphage: error: " << e.path1().string() << ": " << e.code().message() << "\n";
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
  if (morphage::outputSignalDeferred() != 0)
    std::cerr << "morphage: interrupted while the outputs were renamed into place; they are complete\n";
  return 0;
}
