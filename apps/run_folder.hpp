#pragma once
// The run folder of spec/interface.md: created only after all input is valid.
#include <string>

#include "core/config.hpp"

namespace vpump {

struct RunFolder {
  std::string path;
  std::string fields;  // path + "/fields"
  /// Creates the folder and fields/ and writes config.resolved.ini.
  static RunFolder create(const std::string& path, const Config& config, bool with_fields);
  [[nodiscard]] std::string file(const std::string& name) const { return path + "/" + name; }
};

/// The run folder for options `out` (if given) or [output] dir.
std::string run_folder_path(const std::string& out, const Config& config);

}  // namespace vpump
