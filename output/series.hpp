#pragma once
// series.h5: named 1D time series, appended row by row and flushed to
// chunked, extendible HDF5 datasets (serial HDF5). A file closed at any flush
// holds every row appended up to it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vpump {

class SeriesFile {
 public:
  /// Creates (truncates) `path` with one dataset per column, each with a "units" attribute.
  SeriesFile(const std::string& path, std::vector<std::string> columns, std::vector<std::string> units);
  ~SeriesFile();
  SeriesFile(const SeriesFile&) = delete;
  SeriesFile& operator=(const SeriesFile&) = delete;

  void append(const std::vector<double>& row);
  /// Writes buffered rows to the file and flushes HDF5's caches.
  void flush();
  /// A scalar attribute on the root group (run metadata).
  void attribute(const std::string& name, double value);
  [[nodiscard]] std::uint64_t rows() const { return written_ + buffered_rows(); }

 private:
  [[nodiscard]] std::uint64_t buffered_rows() const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> buffer_;
  std::uint64_t written_ = 0;
};

/// Reads one 1D double dataset (used by tests and tools); throws InputError if absent.
std::vector<double> read_series(const std::string& path, const std::string& dataset);

}  // namespace vpump
