// The `morphage` command. Subcommands live in their own files and register themselves
// (command.hpp); this file only parses, dispatches and turns errors into exit codes.
#include <morphage/config.hpp>
#include <morphage/core/error.hpp>

#include <cstdio>
#include <iostream>

#include "command.hpp"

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
  CLI::App app{"morphage: statistical 3D face modeling and aging simulation"};
  app.set_version_flag("--version", std::string("morphage ") + morphage::versionString());
  app.require_subcommand(1);
  for (const auto& setup : morphage_cli::commandRegistry()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const morphage::Cancelled& e) {
    std::cerr << "\nmorphage: " << e.what() << "\n";
    return 130;
  } catch (const morphage::Error& e) {
    std::cerr << "\nmorphage: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "\nmorphage: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
