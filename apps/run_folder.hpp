#pragma once
// The run folder (docs/design.md): created only after all input is valid.
#include <string>
#include <vector>

#include "core/config.hpp"

namespace vpump {

struct RunFolder {
  std::string path;
  std::string fields;  // path + "/fields"
  /// Creates the folder and fields/ and writes config.resolved.ini. A folder
  /// that already holds a run's files (run_files()) is refused with InputError
  /// (exit 2, nothing touched) unless `force`, which removes those files first:
  /// a run never mixes its files with another run's.
  static RunFolder create(const std::string& path, const Config& config, bool with_fields, bool force);
  /// The folder of a restarted run: it must exist and hold the run's
  /// series.h5; config.resolved.ini is rewritten and a stale checkpoint
  /// temporary removed. Nothing else is touched.
  static RunFolder reopen(const std::string& path, const Config& config, bool with_fields);
  /// Makes sure fields/ exists (a failing run writes its last state there).
  void ensure_fields() const;
  /// The entries a run writes into its folder.
  static const std::vector<std::string>& run_files();
  [[nodiscard]] std::string file(const std::string& name) const { return path + "/" + name; }
};

/// The run folder for options `out` (if given) or [output] dir.
std::string run_folder_path(const std::string& out, const Config& config);

}  // namespace vpump
