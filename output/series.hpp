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
  /// Reopens an existing series for a restarted run: every column must exist
  /// and hold at least `rows` rows; rows past `rows` (written after the
  /// checkpoint) are cut off, and appending goes on from there. A missing,
  /// unreadable or too short file is an InputError (exit 2).
  struct Resume {
    std::uint64_t rows = 0;
  };
  SeriesFile(const std::string& path, std::vector<std::string> columns, Resume resume);
  ~SeriesFile();
  SeriesFile(const SeriesFile&) = delete;
  SeriesFile& operator=(const SeriesFile&) = delete;

  void append(const std::vector<double>& row);
  /// Writes buffered rows to the file and flushes HDF5's caches.
  void flush();
  /// A scalar attribute on the root group (run metadata); replaces an earlier one.
  void attribute(const std::string& name, double value);
  /// A fixed dataset (row-major, dims as given, 1 or 2 of them), written now;
  /// "group/name" creates the group, and an earlier dataset of that name is
  /// replaced. Used for results known at the end of a run.
  void write_dataset(const std::string& name, const std::vector<std::size_t>& dims, const std::vector<double>& values,
                     const std::string& units);
  [[nodiscard]] std::uint64_t rows() const { return written_ + buffered_rows(); }
  [[nodiscard]] long long handle() const;  // the HDF5 file id, for MatrixSeries
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  [[nodiscard]] std::uint64_t buffered_rows() const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> buffer_;
  std::uint64_t written_ = 0;
};

/// A 2D series [rows x width], appended one row at a time, e.g. Q at several
/// sections. It lives in the same file as a SeriesFile and is flushed with it.
class MatrixSeries {
 public:
  MatrixSeries(SeriesFile& file, const std::string& name, std::size_t width, const std::string& units);
  /// Reopens it for a restarted run, cut to `rows` rows (as SeriesFile::Resume).
  MatrixSeries(SeriesFile& file, const std::string& name, std::size_t width, SeriesFile::Resume resume);
  ~MatrixSeries();
  MatrixSeries(const MatrixSeries&) = delete;
  MatrixSeries& operator=(const MatrixSeries&) = delete;
  void append(const std::vector<double>& row);
  void flush();

 private:
  long long dataset_ = -1;
  std::size_t width_;
  std::vector<double> buffer_;
  std::uint64_t written_ = 0;
};

/// Whether `path` can resume at `rows` rows: readable HDF5 whose datasets
/// (1D series or 2D [rows x width] matrices) all exist and hold at least
/// `rows` rows. Opens it read-only; throws InputError naming what is wrong.
void check_resumable(const std::string& path, const std::vector<std::string>& datasets, std::uint64_t rows);

/// Reads one 1D double dataset (used by tests and tools); throws InputError if absent.
std::vector<double> read_series(const std::string& path, const std::string& dataset);

}  // namespace vpump
