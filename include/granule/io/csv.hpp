// SPDX-License-Identifier: MIT
#pragma once
// Minimal CSV output: a header line, then rows of numbers written with full precision. The file
// is written atomically with checked writes (io/output_file.hpp): close() renames the complete
// file into place and throws Error naming the file on any write error (disk full, I/O error), so
// a failed write never leaves a truncated CSV where a complete one is expected.
#include <cmath>
#include <cstdio>
#include <exception>
#include <granule/core/error.hpp>
#include <granule/io/output_file.hpp>
#include <initializer_list>
#include <string>
#include <string_view>

namespace granule::io {

class CsvWriter {
 public:
  CsvWriter() = default;
  /// Opens `path` (its temporary file) and writes the comma-separated `header`. Throws Error on
  /// failure.
  CsvWriter(const std::string& path, std::string_view header,
            OutputFile::Mode mode = OutputFile::Mode::atomic) {
    open(path, header, mode);
  }
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  /// Commits the file when destroyed normally (a write error is then lost: call close() to see
  /// it); discards it when destroyed by an exception unwinding the stack.
  ~CsvWriter() {
    if (!f_.is_open()) return;
    if (std::uncaught_exceptions() > unwinding_) {
      f_.discard();
      return;
    }
    try {
      f_.commit();
    } catch (const Error&) {  // a destructor cannot throw; close() reports it
    }
  }

  void open(const std::string& path, std::string_view header,
            OutputFile::Mode mode = OutputFile::Mode::atomic) {
    f_.discard();
    unwinding_ = std::uncaught_exceptions();
    f_.open(path, mode);
    f_.write(header);
    f_.put('\n');
  }
  /// One row; integers print without a decimal point, others with 17 significant digits.
  /// Throws Error naming the file when the write fails.
  void row(std::initializer_list<double> values) {
    bool first = true;
    for (double v : values) {
      if (!first) f_.put(',');
      first = false;
      if (v == static_cast<double>(static_cast<long long>(v)) && std::abs(v) < 1e15)
        f_.printf("%lld", static_cast<long long>(v));
      else
        f_.printf("%.17g", v);
    }
    f_.put('\n');
  }
  void flush() {}  // rows reach the file with close()
  /// Finishes the file (flush, fsync, rename into place). Throws Error naming the file on any
  /// write error; the previous file at the path is then left as it was.
  void close() {
    if (f_.is_open()) f_.commit();
  }
  bool is_open() const { return f_.is_open(); }

 private:
  OutputFile f_;
  int unwinding_ = 0;
};

}  // namespace granule::io
