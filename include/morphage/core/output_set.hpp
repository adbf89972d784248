/// \file output_set.hpp
/// The files a job writes, written as a unit without touching anything else: every output is
/// staged under a hidden temporary name beside its destination and renamed into place, file by
/// file, only when all of them were written. Nothing that the job did not write is ever removed
/// or replaced: other files in an existing output folder stay as they are, and a failed or
/// cancelled job removes only its own staged files and the folders it created (while empty).
///
/// Every temporary and every created folder is also listed in a process-wide, async-signal-safe
/// registry, so a program's signal handler can remove the debris of an interrupted job with
/// `removeOutputDebrisFromSignalHandler()` before it exits (the `morphage` command does this on
/// SIGINT, SIGTERM and SIGHUP). The library itself never installs a signal handler.
#pragma once

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#if defined(__linux__)
#include <sys/syscall.h>
#endif
#endif

#include "morphage/core/error.hpp"

namespace morphage {

namespace detail {

/// Process-wide list of what running jobs staged: temporary files ('F'), staging folders ('T',
/// removed with their contents) and created folders ('D', removed only while empty). Each entry
/// is one heap string "K/path" in an atomic slot, so a signal handler can read it without locks.
struct OutputDebrisRegistry {
  static constexpr int kSlots = 1024;
  std::atomic<char*> slots[kSlots];
  std::atomic<int> committing;      ///< renames in progress: a signal now is deferred
  std::atomic<int> deferredSignal;  ///< the signal that arrived while committing (0: none)
  std::atomic<int> inHandler;       ///< set by the handler: released strings are then leaked
  std::atomic<int> openSets;        ///< OutputSets neither committed nor discarded
};
inline OutputDebrisRegistry outputDebris{};  // constant-initialised: usable from any handler

/// Registers `path` of kind 'F', 'T' or 'D'; returns its slot (-1 when the registry is full: the
/// entry is then only cleaned up by the normal, non-signal paths).
inline int registerDebris(char kind, const std::string& path) {
  char* s = static_cast<char*>(std::malloc(path.size() + 3));
  if (!s) return -1;
  s[0] = kind;
  s[1] = '/';
  std::memcpy(s + 2, path.c_str(), path.size() + 1);
  for (int i = 0; i < OutputDebrisRegistry::kSlots; ++i) {
    char* expected = nullptr;
    if (outputDebris.slots[i].compare_exchange_strong(expected, s)) return i;
  }
  std::free(s);
  return -1;
}

/// Forgets a registered entry (it was removed, or renamed into place). The string is freed unless
/// a handler is running, which may be reading it (seq_cst order makes this check sufficient).
inline void releaseDebris(int slot) {
  if (slot < 0) return;
  char* s = outputDebris.slots[slot].exchange(nullptr);
  if (s && !outputDebris.inHandler.load()) std::free(s);
}

#if defined(__linux__)
/// Removes the contents of the open folder `fd` and then `name` in `parent` (async-signal-safe:
/// only open/getdents64/unlinkat/close; depth-limited so the handler's stack stays small).
inline void removeTreeAt(int parent, const char* name, int depth) {
  if (depth > 12) return;
  const int fd = ::openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd >= 0) {
    alignas(8) char buf[2048];
    for (int pass = 0; pass < 64; ++pass) {
      bool removed = false;
      ::lseek(fd, 0, SEEK_SET);
      for (;;) {
        const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
        if (n <= 0) break;
        for (long off = 0; off < n;) {
          // struct linux_dirent64: u64 ino, s64 off, u16 reclen, u8 type, char name[]
          unsigned short reclen;
          std::memcpy(&reclen, buf + off + 16, sizeof reclen);
          const char* entry = buf + off + 19;
          off += reclen;
          if (entry[0] == '.' && (entry[1] == 0 || (entry[1] == '.' && entry[2] == 0))) continue;
          if (::unlinkat(fd, entry, 0) == 0) {
            removed = true;
          } else if (errno == EISDIR || errno == EPERM) {
            removeTreeAt(fd, entry, depth + 1);
            removed = true;
          }
        }
      }
      if (!removed) break;
    }
    ::close(fd);
  }
  ::unlinkat(parent, name, AT_REMOVEDIR);
}
#endif

}  // namespace detail

/// For a signal handler: removes every temporary file, staging folder and (empty) created folder
/// that running jobs registered. Returns false, doing nothing, while a job is renaming its outputs
/// into place: that signal is recorded (outputSignalDeferred()) and the job completes, since its
/// outputs are then whole. Uses only async-signal-safe calls; call it, then `_exit`.
inline bool removeOutputDebrisFromSignalHandler(int signal) noexcept {
  auto& r = detail::outputDebris;
  if (r.committing.load() > 0) {
    r.deferredSignal.store(signal);
    return false;
  }
  r.inHandler.store(1);
  using Slots = detail::OutputDebrisRegistry;
  for (int pass = 0; pass < 3; ++pass) {  // files, then staging trees, then created folders
    const char kind = "FTD"[pass];
    for (int round = 0; round < (kind == 'D' ? 16 : 1); ++round)  // nested folders, innermost first
      for (int i = Slots::kSlots - 1; i >= 0; --i) {
        const char* s = r.slots[i].load();
        if (!s || s[0] != kind) continue;
#if defined(__unix__) || defined(__APPLE__)
        if (kind == 'F') ::unlink(s + 2);
        else if (kind == 'D') ::rmdir(s + 2);
#if defined(__linux__)
        else detail::removeTreeAt(AT_FDCWD, s + 2, 0);
#endif
#endif
      }
  }
  return true;
}

/// The signal that arrived while outputs were being renamed into place (0: none).
inline int outputSignalDeferred() noexcept { return detail::outputDebris.deferredSignal.load(); }

namespace detail {

/// A unique hidden temporary name beside `path` (".name.<pid>-<n>.tmp.ext" in its folder: the
/// extension kept, for writers that pick the format by it), so concurrent writers never collide
/// and a listing of the folder shows it as not a result.
inline std::string stagingName(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  long pid = 0;
#if defined(__unix__) || defined(__APPLE__)
  pid = long(::getpid());
#endif
  const std::string name = "." + p.stem().string() + "." + std::to_string(pid) + "-" + std::to_string(counter++) + ".tmp" +
                           p.extension().string();
  return p.has_parent_path() ? (p.parent_path() / name).string() : name;
}

/// Writes `tmp` (the temporary of `path`) by `write`; removes it and rethrows on any failure
/// (stream failures as IOError naming `path`).
inline void writeTemporary(const std::string& path, const std::string& tmp,
                           const std::function<void(std::ostream&)>& write, bool binary) {
  std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
  if (!out) throw IOError(path, "cannot create temporary file " + tmp + ": " + std::strerror(errno));
  try {
    write(out);
    out.flush();
    if (!out) throw IOError(path, "write failed (disk full?)");
    out.close();
    if (!out) throw IOError(path, "closing the temporary file failed");
  } catch (...) {
    out.close();
    std::remove(tmp.c_str());
    throw;
  }
}

/// Renames in progress: a signal arriving meanwhile is deferred (see above). When the renames
/// end while an enclosing job is still open (a model folder written inside a larger job), the
/// deferred signal is raised again now, so it cancels that job; after a job's last commit it stays
/// deferred, since the job's outputs are whole.
class CommitGuard {
public:
  CommitGuard() { outputDebris.committing.fetch_add(1); }
  ~CommitGuard() {
    if (outputDebris.committing.fetch_sub(1) == 1 && outputDebris.openSets.load() > 0) {
      const int sig = outputDebris.deferredSignal.exchange(0);
      if (sig != 0) std::raise(sig);
    }
  }
  CommitGuard(const CommitGuard&) = delete;
  CommitGuard& operator=(const CommitGuard&) = delete;
};

}  // namespace detail

/// Calls `write(stream)` on a hidden temporary beside `path` and renames it to `path` on success.
/// Any exception from `write` removes the temporary and propagates; stream failures throw IOError.
inline void writeAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                            bool binary = true) {
  const std::string tmp = detail::stagingName(path);
  const int slot = detail::registerDebris('F', tmp);
  try {
    detail::writeTemporary(path, tmp, write, binary);
  } catch (...) {
    detail::releaseDebris(slot);
    throw;
  }
  detail::CommitGuard guard;
  const bool renamed = std::rename(tmp.c_str(), path.c_str()) == 0;
  const std::string reason = renamed ? std::string() : std::strerror(errno);
  if (!renamed) std::remove(tmp.c_str());
  detail::releaseDebris(slot);
  if (!renamed) throw IOError(path, "cannot rename temporary file into place: " + reason);
}

/// The outputs of one job (see the file comment). Queue files with add() (written at commit),
/// stage() / stageWith() / stageFile() (written now, so they need not stay in memory) or stageDirectory() (a
/// library writer fills a staging folder; its files are moved into the destination at commit).
/// commit() renames everything into place; a set destroyed without commit() removes its staged
/// files and the folders it created. The stage functions may be called from several threads.
class OutputSet {
public:
  OutputSet() { detail::outputDebris.openSets.fetch_add(1); }
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet() {
    discard();
    close();
  }

  /// Creates `dir` and its missing parents now; the folders created are removed again (while
  /// empty) when the set is discarded. Throws IOError when a part exists and is not a folder.
  void createDirectories(const std::string& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    createDirectoriesLocked(dir);
  }

  /// Queues `path`, written by `write` at commit().
  void add(const std::string& path, std::function<void(std::ostream&)> write, bool binary = true) {
    std::lock_guard<std::mutex> lock(mutex_);
    requireNew(path);
    files_.push_back({path, std::move(write), binary, std::string(), -1});
  }
  /// Queues `path` with the given bytes.
  void addBytes(const std::string& path, std::string bytes) {
    auto data = std::make_shared<std::string>(std::move(bytes));
    add(path, [data](std::ostream& o) { o.write(data->data(), std::streamsize(data->size())); });
  }
  /// Writes `bytes` to the temporary of `path` now and renames it into place at commit() with
  /// the rest. Throws IOError (nothing of it left behind) when the temporary cannot be written.
  void stage(const std::string& path, const std::string& bytes) {
    stageWith(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
  }
  /// Like stage(), with a stream writer.
  void stageWith(const std::string& path, const std::function<void(std::ostream&)>& write, bool binary = true) {
    stageFile(path, [&](const std::string& tmp) { detail::writeTemporary(path, tmp, write, binary); });
  }
  /// Like stage(), for writers that take a path (writeMesh, writeNpy, ...): `write(tmp)` writes
  /// the file at `tmp`, a hidden name beside `path` with the same extension.
  void stageFile(const std::string& path, const std::function<void(const std::string&)>& write) {
    std::string tmp;
    int slot = -1;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      requireNew(path);
      const std::filesystem::path parent = std::filesystem::path(path).parent_path();
      if (!parent.empty()) createDirectoriesLocked(parent.string());
      tmp = detail::stagingName(path);
      slot = detail::registerDebris('F', tmp);
      files_.push_back({path, nullptr, true, tmp, slot});
    }
    try {
      write(tmp);
      if (!std::filesystem::is_regular_file(tmp)) throw IOError(path, "the writer did not write the file");
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      std::remove(tmp.c_str());
      for (std::size_t i = 0; i < files_.size(); ++i)
        if (files_[i].path == path) files_.erase(files_.begin() + std::ptrdiff_t(i));
      detail::releaseDebris(slot);
      throw;
    }
  }

  /// Runs `write(staging)` on a fresh hidden staging folder beside `dir` now; at commit() every
  /// file written there is renamed to the same relative path under `dir` (created as needed).
  /// Other files in `dir` are left alone. An exception from `write` removes the staging folder.
  void stageDirectory(const std::string& dir, const std::function<void(const std::string&)>& write) {
    namespace fs = std::filesystem;
    const fs::path target = fs::path(dir).lexically_normal();
    if (target.empty() || target.filename().empty() || target.filename() == "." || target.filename() == "..")
      throw IOError(dir, "not a usable folder name (give the folder by its name, e.g. out/model)");
    std::error_code ec;
    if (fs::exists(target, ec) && !fs::is_directory(target, ec)) throw IOError(dir, "exists and is not a folder");
    std::string staging;
    int slot = -1;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& d : dirs_)
        if (d.target == target.string()) throw InvalidArgument("OutputSet: the folder " + dir + " is staged twice");
      const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
      createDirectoriesLocked(parent.string());
      staging = detail::stagingName(target.string());
      slot = detail::registerDebris('T', staging);
      if (!fs::create_directory(staging, ec)) {
        detail::releaseDebris(slot);
        throw IOError(dir, "cannot create the staging folder " + staging + ": " + ec.message());
      }
      dirs_.push_back({target.string(), staging, slot, {}});
    }
    try {
      write(staging);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      fs::remove_all(staging, ec);
      for (std::size_t i = 0; i < dirs_.size(); ++i)
        if (dirs_[i].staging == staging) dirs_.erase(dirs_.begin() + std::ptrdiff_t(i));
      detail::releaseDebris(slot);
      throw;
    }
  }

  /// Throws IOError unless the folder of `path` exists or can be created, and `path` is not a folder.
  static void checkWritable(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path p(path);
    if (p.empty()) throw IOError(path, "empty output path");
    if (fs::is_directory(p, ec)) throw IOError(path, "is a folder, expected a file name");
    for (fs::path a = p.parent_path(); !a.empty(); a = a.parent_path()) {
      const auto st = fs::status(a, ec);
      if (fs::is_directory(st)) break;
      if (fs::exists(st)) throw IOError(path, a.string() + " is not a folder");
      if (a == a.parent_path()) break;
    }
  }

  /// Writes what add() queued, then renames every staged file into place; the set is empty
  /// afterwards and keeps the folders it created. A failure before the renames leaves every
  /// destination as it was.
  void commit() {
    namespace fs = std::filesystem;
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      for (const auto& f : files_) checkWritable(f.path);
      for (auto& f : files_) {
        if (!f.staged.empty()) continue;
        const fs::path parent = fs::path(f.path).parent_path();
        if (!parent.empty()) createDirectoriesLocked(parent.string());
        f.staged = detail::stagingName(f.path);
        f.slot = detail::registerDebris('F', f.staged);
        detail::writeTemporary(f.path, f.staged, f.write, f.binary);
      }
      // Staged folders: every file's destination checked (and folders made) before any rename.
      for (auto& d : dirs_) {
        d.moves.clear();
        std::error_code ec;
        for (fs::recursive_directory_iterator it(d.staging, ec), end; !ec && it != end; it.increment(ec)) {
          if (it->is_directory()) continue;
          const fs::path rel = fs::relative(it->path(), d.staging);
          const fs::path dest = fs::path(d.target) / rel;
          if (fs::is_directory(dest)) throw IOError(dest.string(), "is a folder; the output file cannot replace it");
          d.moves.emplace_back(it->path().string(), dest.string());
        }
        if (ec) throw IOError(d.staging, "cannot list the staging folder: " + ec.message());
        for (const auto& m : d.moves) createDirectoriesLocked(fs::path(m.second).parent_path().string());
      }
    } catch (...) {
      discardLocked();
      throw;
    }
    close();  // before the guard: an enclosing job still open is what re-raises a deferred signal
    detail::CommitGuard guard;
    std::string failedPath, reason;
    for (auto& f : files_) {
      if (failedPath.empty() && std::rename(f.staged.c_str(), f.path.c_str()) != 0) {
        failedPath = f.path;
        reason = std::strerror(errno);
      }
      if (!failedPath.empty()) std::remove(f.staged.c_str());
      detail::releaseDebris(f.slot);
    }
    for (auto& d : dirs_) {
      for (const auto& m : d.moves)
        if (failedPath.empty() && std::rename(m.first.c_str(), m.second.c_str()) != 0) {
          failedPath = m.second;
          reason = std::strerror(errno);
        }
      std::error_code ec;
      fs::remove_all(d.staging, ec);
      detail::releaseDebris(d.slot);
    }
    files_.clear();
    dirs_.clear();
    for (const auto& c : created_) detail::releaseDebris(c.slot);
    created_.clear();
    if (!failedPath.empty()) throw IOError(failedPath, "cannot rename the staged file into place: " + reason);
  }

  /// Removes everything staged so far and the folders created (while empty); the set is empty.
  void discard() {
    std::lock_guard<std::mutex> lock(mutex_);
    discardLocked();
  }

  /// Number of queued or staged files (a staged folder counts once).
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return files_.size() + dirs_.size();
  }

private:
  struct File {
    std::string path;
    std::function<void(std::ostream&)> write;
    bool binary;
    std::string staged;  ///< the temporary, once written
    int slot;            ///< its debris registry slot
  };
  struct Folder {
    std::string target, staging;
    int slot;
    std::vector<std::pair<std::string, std::string>> moves;
  };
  struct Created {
    std::string path;
    int slot;
  };

  void close() {
    if (open_) detail::outputDebris.openSets.fetch_sub(1);
    open_ = false;
  }

  void requireNew(const std::string& path) const {
    for (const auto& f : files_)
      if (f.path == path) throw InvalidArgument("OutputSet: " + path + " is written twice");
  }

  void createDirectoriesLocked(const std::string& dir) {
    namespace fs = std::filesystem;
    if (dir.empty()) return;
    std::error_code ec;
    std::vector<fs::path> missing;
    for (fs::path a = fs::path(dir).lexically_normal(); !a.empty(); a = a.parent_path()) {
      const auto st = fs::status(a, ec);
      if (fs::is_directory(st)) break;
      if (fs::exists(st)) throw IOError(dir, a.string() + " exists and is not a folder");
      missing.push_back(a);
      if (a == a.parent_path() || a.filename().empty()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      const int slot = detail::registerDebris('D', it->string());
      if (!fs::create_directory(*it, ec)) {
        detail::releaseDebris(slot);
        if (fs::is_directory(*it)) continue;  // made meanwhile by someone else: not ours
        throw IOError(dir, "cannot create the folder " + it->string() + ": " +
                               (ec ? ec.message() : std::string("it exists and is not a folder")));
      }
      created_.push_back({it->string(), slot});
    }
  }

  void discardLocked() {
    std::error_code ec;
    for (const auto& f : files_) {
      if (!f.staged.empty()) std::remove(f.staged.c_str());
      detail::releaseDebris(f.slot);
    }
    for (const auto& d : dirs_) {
      std::filesystem::remove_all(d.staging, ec);
      detail::releaseDebris(d.slot);
    }
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
      std::filesystem::remove(it->path, ec);  // only while empty: a folder is never emptied
      detail::releaseDebris(it->slot);
    }
    files_.clear();
    dirs_.clear();
    created_.clear();
  }

  std::vector<File> files_;
  std::vector<Folder> dirs_;
  std::vector<Created> created_;
  bool open_ = true;
  mutable std::mutex mutex_;
};

/// Writes a folder of files by `write(staging)` as one OutputSet: see stageDirectory().
inline void writeDirectoryFiles(const std::string& dir, const std::function<void(const std::string&)>& write) {
  OutputSet out;
  out.stageDirectory(dir, write);
  out.commit();
}

}  // namespace morphage
