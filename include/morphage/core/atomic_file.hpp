/// \file atomic_file.hpp
/// Atomic file writing: data goes to a temporary next to the target, which is renamed over the
/// target only when everything was written and flushed. A failed or interrupted write never
/// leaves a half-written file under the target's name. Directories of several files (model
/// directories) are written the same way as a unit: into a temporary sibling folder, swapped in
/// only when every file is there.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <fstream>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "morphage/core/error.hpp"

namespace morphage {

namespace detail {

/// A unique temporary name next to `path`, so concurrent writers in one folder never collide.
inline std::string temporaryName(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  return path + ".tmp" + std::to_string(rd() % 1000000u) + "_" + std::to_string(counter++);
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

}  // namespace detail

/// Calls `write(stream)` on a temporary file and renames it to `path` on success. Any exception
/// from `write` removes the temporary and propagates; stream failures throw IOError.
inline void writeAtomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                            bool binary = true) {
  const std::string tmp = detail::temporaryName(path);
  detail::writeTemporary(path, tmp, write, binary);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(tmp.c_str());
    throw IOError(path, "cannot rename temporary file into place: " + reason);
  }
}

/// Reads a whole regular file into a string; throws IOError when it cannot (with the OS reason),
/// and for anything that is not a regular file (a folder, /dev/zero, a FIFO: they could be read
/// without end).
/// Throws IOError when `path` exists but is not a regular file (a folder, a device such as
/// /dev/zero, a FIFO): readers call it before reading, so nothing is read without end.
inline void requireRegularFile(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw IOError(path, std::filesystem::is_directory(st) ? "is a directory, expected a file" : "is not a regular file");
}

inline std::string readFileBytes(const std::string& path) {
  requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path, std::string("cannot open for reading: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IOError(path, "cannot determine file size");
  std::string bytes(std::size_t(size), '\0');
  in.seekg(0, std::ios::beg);
  if (size > 0 && !in.read(&bytes[0], size)) throw IOError(path, "read failed");
  return bytes;
}

/// The files of one command's result, written as a unit: add() queues each file's writer;
/// commit() writes every file to a temporary next to its target first and renames them into place
/// only when all were written, so a failure (a full disk, a bad path, an exception in a writer)
/// leaves none of the targets changed. checkWritable() refuses unusable locations up front, before
/// a long computation runs.
class AtomicFileSet {
public:
  AtomicFileSet() = default;
  AtomicFileSet(const AtomicFileSet&) = delete;
  AtomicFileSet& operator=(const AtomicFileSet&) = delete;
  /// A set that was never committed removes the temporaries stage() wrote.
  ~AtomicFileSet() {
    for (const auto& e : entries_)
      if (!e.staged.empty()) std::remove(e.staged.c_str());
  }

  /// Queues `path`, written by `write` at commit().
  void add(const std::string& path, std::function<void(std::ostream&)> write, bool binary = true) {
    std::lock_guard<std::mutex> lock(mutex_);
    requireNew(path);
    entries_.push_back({path, std::move(write), binary, std::string()});
  }
  /// Writes `bytes` to the temporary of `path` now (so they need not stay in memory) and
  /// renames it into place at commit() with the rest. Safe to call from several threads.
  /// Throws IOError (nothing of it left behind) when the temporary cannot be written.
  void stage(const std::string& path, const std::string& bytes) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      requireNew(path);
      entries_.push_back({path, nullptr, true, std::string()});
    }
    const std::string tmp = detail::temporaryName(path);
    try {
      detail::writeTemporary(path, tmp, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); }, true);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      for (std::size_t i = 0; i < entries_.size(); ++i)
        if (entries_[i].path == path) entries_.erase(entries_.begin() + std::ptrdiff_t(i));
      throw;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& e : entries_)
      if (e.path == path) e.staged = tmp;
  }
  /// Queues `path` with the given bytes.
  void addBytes(const std::string& path, std::string bytes) {
    auto data = std::make_shared<std::string>(std::move(bytes));
    add(path, [data](std::ostream& o) { o.write(data->data(), std::streamsize(data->size())); });
  }
  /// Throws IOError unless the folder of `path` exists and `path` is not a folder.
  static void checkWritable(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path p(path);
    const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec)) throw IOError(path, "the folder " + parent.string() + " does not exist");
    if (fs::is_directory(p, ec)) throw IOError(path, "is a directory");
  }
  /// Writes all queued files as a unit (see the class comment); the set is empty afterwards.
  void commit() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> temps;
    auto cleanup = [&] {
      for (const auto& t : temps) std::remove(t.c_str());
      for (const auto& e : entries_)
        if (!e.staged.empty()) std::remove(e.staged.c_str());
      entries_.clear();
    };
    try {
      for (const auto& e : entries_) checkWritable(e.path);
      for (const auto& e : entries_) {
        if (!e.staged.empty()) {
          temps.push_back(e.staged);
          continue;
        }
        if (!e.write) throw IOError(e.path, "was staged but its temporary file was never written");
        const std::string tmp = detail::temporaryName(e.path);
        temps.push_back(tmp);
        detail::writeTemporary(e.path, tmp, e.write, e.binary);
      }
    } catch (...) {
      cleanup();
      throw;
    }
    for (auto& e : entries_) e.staged.clear();  // owned by `temps` from here
    for (std::size_t i = 0; i < entries_.size(); ++i)
      if (std::rename(temps[i].c_str(), entries_[i].path.c_str()) != 0) {
        const std::string reason = std::strerror(errno);
        for (std::size_t j = i; j < temps.size(); ++j) std::remove(temps[j].c_str());
        const std::string path = entries_[i].path;
        entries_.clear();
        throw IOError(path, "cannot rename temporary file into place: " + reason);
      }
    entries_.clear();
  }
  std::size_t size() const noexcept { return entries_.size(); }

private:
  struct Entry {
    std::string path;
    std::function<void(std::ostream&)> write;
    bool binary;
    std::string staged;  ///< temporary already written by stage()
  };

  void requireNew(const std::string& path) const {
    for (const auto& e : entries_)
      if (e.path == path) throw InvalidArgument("AtomicFileSet: " + path + " is written twice");
  }
  std::vector<Entry> entries_;
  mutable std::mutex mutex_;
};

/// Writes a whole directory as a unit: `write(tmp)` fills a fresh temporary folder next to
/// `dir`; on success the folder replaces `dir` (an existing `dir` is moved aside first and
/// removed after the swap), so `dir` holds either all of the old files or all of the new ones,
/// never a mix. Any exception from `write` removes the temporary folder and propagates; a
/// non-directory at `dir` is refused before `write` runs. IOError carries the OS reason.
inline void writeDirectoryAtomically(const std::string& dir, const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target = fs::path(dir).lexically_normal();
  if (target.empty() || target.filename().empty() || target.filename() == "." || target.filename() == "..")
    throw IOError(dir, "not a usable directory name");
  if (fs::exists(target, ec) && !fs::is_directory(target, ec)) throw IOError(dir, "exists and is not a directory");
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) throw IOError(dir, "cannot create the parent folder: " + ec.message());
  }
  std::random_device rd;
  const std::string suffix = std::to_string(rd() % 1000000u);
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp" + suffix);
  const fs::path old = parent / ("." + target.filename().string() + ".old" + suffix);
  fs::create_directory(tmp, ec);
  if (ec) throw IOError(dir, "cannot create temporary folder " + tmp.string() + ": " + ec.message());
  try {
    write(tmp.string());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  const bool hadOld = fs::exists(target, ec);
  if (hadOld) {
    fs::rename(target, old, ec);
    if (ec) {
      std::error_code ignore;
      fs::remove_all(tmp, ignore);
      throw IOError(dir, "cannot move the existing folder aside: " + ec.message());
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    if (hadOld) fs::rename(old, target, ignore);
    fs::remove_all(tmp, ignore);
    throw IOError(dir, "cannot move the new folder into place: " + ec.message());
  }
  if (hadOld) fs::remove_all(old, ec);
}

}  // namespace morphage
