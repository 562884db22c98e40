// SPDX-License-Identifier: MIT
#pragma once
// How the Hall example reads the files it is given (case file, cloud_file, STL files) and guards
// its output directory:
//   read_input_file   the whole file as text, refusing a directory, an unreadable or empty
//                     file, and anything longer than a limit (so /dev/zero or a huge file
//                     cannot exhaust memory); errors are CaseErrors naming the key and path
//   check_input_file  the same checks for a file another reader opens (the STL files)
//   OutputLock        an exclusive flock on DIR/.lock for the lifetime of a run
// Limits: kMaxCaseBytes, kMaxCloudBytes, kMaxStlBytes below (kMaxJsonDepth: case_file.hpp).
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>

#include "case_file.hpp"

namespace hall {

inline constexpr std::size_t kMaxCaseBytes = 1u << 20;            ///< case file: 1 MiB
inline constexpr std::size_t kMaxCloudBytes = 512u << 20;         ///< cloud_file: 512 MiB
inline constexpr std::uint64_t kMaxStlBytes = 1024ull << 20;      ///< each STL file: 1 GiB

inline std::string size_text(std::uint64_t bytes) {
  char b[64];
  if (bytes >= (1ull << 20))
    std::snprintf(b, sizeof b, "%llu MiB", static_cast<unsigned long long>(bytes >> 20));
  else
    std::snprintf(b, sizeof b, "%llu bytes", static_cast<unsigned long long>(bytes));
  return b;
}

namespace detail {
/// Refuses a directory or a path that cannot be stat'ed; returns the stat result.
inline struct stat stat_input(const std::string& key, const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw CaseError(key, path, std::string("cannot open the file (") + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw CaseError(key, path, "is a directory, not a file");
  return st;
}
}  // namespace detail

/// The checks read_input_file makes, for a file some other reader opens: not a directory,
/// readable, a regular file of 1 byte to max_bytes.
inline void check_input_file(const std::string& key, const std::string& path,
                             std::uint64_t max_bytes) {
  const struct stat st = detail::stat_input(key, path);
  if (::access(path.c_str(), R_OK) != 0)
    throw CaseError(key, path, std::string("cannot read the file (") + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) throw CaseError(key, path, "is not a regular file");
  if (st.st_size == 0) throw CaseError(key, path, "is empty");
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
    throw CaseError(key, path, "is larger than the limit of " + size_text(max_bytes));
}

/// The whole content of `path` (at most max_bytes; devices and pipes are read up to the limit).
/// Throws CaseError naming `key` and the path for a directory, an unreadable or empty file, or
/// one longer than max_bytes.
inline std::string read_input_file(const std::string& key, const std::string& path,
                                   std::size_t max_bytes) {
  const struct stat st = detail::stat_input(key, path);
  if (S_ISREG(st.st_mode) && static_cast<std::uint64_t>(st.st_size) > max_bytes)
    throw CaseError(key, path, "is larger than the limit of " + size_text(max_bytes));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f)
    throw CaseError(key, path, std::string("cannot open the file (") + std::strerror(errno) + ")");
  std::string text;
  char buf[1 << 16];
  std::size_t got;
  bool too_long = false;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) {
    if (text.size() + got > max_bytes) {
      too_long = true;
      break;
    }
    text.append(buf, got);
  }
  const bool error = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (too_long) throw CaseError(key, path, "is larger than the limit of " + size_text(max_bytes));
  if (error)
    throw CaseError(key, path, std::string("cannot read the file (") + std::strerror(err) + ")");
  if (text.empty()) throw CaseError(key, path, "is empty");
  return text;
}

/// An exclusive lock on DIR/.lock, held until destroyed (or the process ends): a second run on
/// the same output directory fails at once instead of mixing its files with the first's.
class OutputLock {
 public:
  OutputLock() = default;
  /// Locks DIR/.lock (DIR must exist); throws CaseError when another process holds it.
  explicit OutputLock(const std::string& dir) {
    const std::string path = dir + "/.lock";
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw CaseError("--out", dir,
                      std::string("cannot create the lock file .lock (") + std::strerror(errno) + ")");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      ::close(fd_);
      fd_ = -1;
      if (e == EWOULDBLOCK)
        throw CaseError("--out", dir,
                        "another hall_flow run is using this directory (" + path + " is locked)");
      throw CaseError("--out", dir, std::string("cannot lock .lock (") + std::strerror(e) + ")");
    }
  }
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  OutputLock(OutputLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  OutputLock& operator=(OutputLock&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }
  ~OutputLock() {
    if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the lock
  }
  bool locked() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace hall
