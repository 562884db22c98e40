// SPDX-License-Identifier: MIT
#pragma once
// OutputFile: an output file written atomically and with every write checked. The bytes go to a
// temporary file next to the target (PATH.<pid>.tmp, same directory, so the rename stays on one
// file system); commit() flushes, checks the stream's error state, fsyncs, closes and renames it
// over PATH. Any failure (disk full, file too large, I/O error) throws granule::Error naming PATH
// and the system's reason, and removes the temporary file: a reader sees either the previous
// complete file or the new complete file, never a truncated one. A file destroyed without
// commit() (an exception unwinding past it) is discarded the same way.
// Mode::direct writes straight into PATH (a device such as /dev/stdout or /dev/full, or a path
// whose directory cannot hold a temporary file), with the same checked writes but no rename.
#include <granule/core/error.hpp>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>
#endif

namespace granule::io {

class OutputFile {
 public:
  enum class Mode { atomic, direct };

  OutputFile() = default;
  explicit OutputFile(std::string path, Mode mode = Mode::atomic) { open(std::move(path), mode); }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  OutputFile(OutputFile&& o) noexcept { swap(o); }
  OutputFile& operator=(OutputFile&& o) noexcept {
    if (this != &o) {
      discard();
      swap(o);
    }
    return *this;
  }
  ~OutputFile() { discard(); }

  /// Opens PATH for writing (atomic: its temporary file). Throws Error naming PATH on failure.
  void open(std::string path, Mode mode = Mode::atomic) {
    discard();
    path_ = std::move(path);
    mode_ = mode;
    tmp_ = mode == Mode::atomic ? temp_name(path_) : path_;
    f_ = std::fopen(tmp_.c_str(), "wb");
    if (!f_) fail("cannot open for writing", errno);
  }
  bool is_open() const { return f_ != nullptr; }
  /// The file's final path.
  const std::string& path() const { return path_; }

  /// Appends bytes; throws Error naming the file when the stream refuses them.
  void write(const void* data, std::size_t n) {
    check_open();
    if (n != 0 && std::fwrite(data, 1, n, f_) != n) fail("write failed", errno);
  }
  void write(std::string_view s) { write(s.data(), s.size()); }
  /// printf-style text, checked.
#if defined(__GNUC__)
  __attribute__((format(printf, 2, 3)))
#endif
  void printf(const char* fmt, ...) {
    check_open();
    std::va_list ap;
    va_start(ap, fmt);
    const int r = std::vfprintf(f_, fmt, ap);
    va_end(ap);
    if (r < 0) fail("write failed", errno);
  }
  void put(char c) {
    check_open();
    if (std::fputc(c, f_) == EOF) fail("write failed", errno);
  }

  /// Flushes, fsyncs and closes the file and (atomic mode) renames it over the target. Throws
  /// Error naming the file on any failure; the target is then left as it was.
  void commit() {
    check_open();
    int err = 0;
    if (std::fflush(f_) != 0 || std::ferror(f_)) err = errno != 0 ? errno : EIO;
#if defined(__unix__) || defined(__APPLE__)
    if (err == 0 && mode_ == Mode::atomic && ::fsync(::fileno(f_)) != 0) err = errno;
#endif
    if (std::fclose(f_) != 0 && err == 0) err = errno != 0 ? errno : EIO;
    f_ = nullptr;
    if (err != 0) {
      if (mode_ == Mode::atomic) std::remove(tmp_.c_str());
      fail("write failed", err);
    }
    if (mode_ == Mode::atomic && std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      const int e = errno;
      std::remove(tmp_.c_str());
      fail("cannot rename the temporary file into place", e);
    }
  }
  /// Closes without committing: the temporary file is removed, the target left untouched.
  void discard() noexcept {
    if (!f_) return;
    std::fclose(f_);
    f_ = nullptr;
    if (mode_ == Mode::atomic) std::remove(tmp_.c_str());
  }

  /// The temporary file PATH.<pid>.tmp next to PATH.
  static std::string temp_name(const std::string& path) {
#if defined(__unix__) || defined(__APPLE__)
    return path + "." + std::to_string(static_cast<long long>(::getpid())) + ".tmp";
#else
    return path + ".tmp";
#endif
  }

 private:
  void check_open() const {
    if (!f_) throw Error("cannot write " + (path_.empty() ? std::string("(no file)") : path_) +
                         ": the file is not open");
  }
  [[noreturn]] void fail(const char* what, int err) {
    if (f_) discard();
    throw Error("cannot write " + path_ + ": " + what +
                (err != 0 ? std::string(" (") + std::strerror(err) + ")" : std::string()));
  }
  void swap(OutputFile& o) noexcept {
    std::swap(f_, o.f_);
    std::swap(path_, o.path_);
    std::swap(tmp_, o.tmp_);
    std::swap(mode_, o.mode_);
  }

  std::FILE* f_ = nullptr;
  std::string path_, tmp_;
  Mode mode_ = Mode::atomic;
};

/// Writes `text` to PATH atomically (OutputFile); throws Error naming PATH on failure.
inline void write_file_atomically(const std::string& path, std::string_view text) {
  OutputFile f(path);
  f.write(text);
  f.commit();
}

}  // namespace granule::io
