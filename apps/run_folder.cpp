#include "apps/run_folder.hpp"

#include <filesystem>
#include <fmt/format.h>

#include "core/error.hpp"
#include "output/summary.hpp"

namespace vpump {

std::string run_folder_path(const std::string& out, const Config& config) {
  const std::string path = out.empty() ? config.text("output.dir") : out;
  if (path.empty()) config.reject("output.dir", "a non-empty folder path");
  return path;
}

RunFolder RunFolder::create(const std::string& path, const Config& config, bool with_fields) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(path) && !fs::is_directory(path))
    throw InputError(fmt::format("{}: run folder exists and is not a folder; accepted: a new or existing folder", path));
  fs::create_directories(path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create run folder: {}", path, ec.message()));
  RunFolder rf{path, path + "/fields"};
  if (with_fields) {
    fs::create_directories(rf.fields, ec);
    if (ec) throw InputError(fmt::format("{}: cannot create folder: {}", rf.fields, ec.message()));
  }
  write_text(rf.file("config.resolved.ini"), config.resolved_ini());
  return rf;
}

}  // namespace vpump
