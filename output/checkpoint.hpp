#pragma once
// Checkpoint files (HDF5): everything a run needs to continue bit for bit.
//
// Layout: root attributes hold the scalars and texts (format, solver, model,
// step, the configuration, ...); one dataset per array, each carrying the
// FNV-1a hash of its bytes. A checkpoint is written to PATH.tmp and renamed
// onto PATH when complete, so PATH is always either the previous or the new
// complete checkpoint, never a half-written one.
//
// Reading checks the format tag, every array's length and hash: a truncated,
// corrupt or foreign file is an InputError (exit 2) naming the file and what
// is wrong with it, never a crash.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vpump {

inline constexpr const char* checkpoint_format = "vpump-checkpoint-1";

/// FNV-1a over the bytes of n doubles.
std::uint64_t fnv1a(const double* data, std::size_t n);

class CheckpointWriter {
 public:
  /// Starts PATH.tmp (any stale PATH.tmp is replaced).
  explicit CheckpointWriter(std::string path);
  ~CheckpointWriter();  // without commit(): the temporary file is removed
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  void text(const std::string& name, const std::string& value);
  void integer(const std::string& name, long long value);
  void real(const std::string& name, double value);
  void array(const std::string& name, const double* data, std::size_t n);
  void array(const std::string& name, const std::vector<double>& v) { array(name, v.data(), v.size()); }
  /// Closes the file, flushes it to disk and renames it onto PATH.
  void commit();

 private:
  std::string path_, tmp_;
  long long file_ = -1;
};

class CheckpointReader {
 public:
  /// Opens and checks PATH: an HDF5 file with the checkpoint format tag.
  explicit CheckpointReader(std::string path);
  ~CheckpointReader();
  CheckpointReader(const CheckpointReader&) = delete;
  CheckpointReader& operator=(const CheckpointReader&) = delete;

  [[nodiscard]] std::string text(const std::string& name) const;
  [[nodiscard]] long long integer(const std::string& name) const;
  [[nodiscard]] double real(const std::string& name) const;
  /// The array, its hash checked.
  [[nodiscard]] std::vector<double> array(const std::string& name) const;
  /// Reads every array and checks its hash: a restart calls it before it
  /// touches its run folder, so a corrupt checkpoint changes nothing.
  void verify() const;
  /// Into `data`, which must hold exactly n doubles.
  void array_into(const std::string& name, double* data, std::size_t n) const;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& what) const;
  std::string path_;
  long long file_ = -1;
};

}  // namespace vpump
