#include "apps/run_folder.hpp"

#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.hpp"
#include "output/summary.hpp"

namespace vpump {

std::string run_folder_path(const std::string& out, const Config& config) {
  const std::string path = out.empty() ? config.text("output.dir") : out;
  if (path.empty()) config.reject("output.dir", "a non-empty folder path");
  return path;
}

const std::vector<std::string>& RunFolder::run_files() {
  static const std::vector<std::string> files{"summary.json", "series.h5", "config.resolved.ini", "fields", "checkpoint.h5",
                                                  "checkpoint.h5.tmp"};
  return files;
}

RunFolder RunFolder::create(const std::string& path, const Config& config, bool with_fields, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(path) && !fs::is_directory(path))
    throw InputError(fmt::format("{}: run folder exists and is not a folder; accepted: a new or existing folder", path));
  std::vector<std::string> earlier;
  for (const auto& name : run_files())
    if (fs::exists(fs::path(path) / name)) earlier.push_back(name);
  if (!earlier.empty() && !force)
    throw InputError(fmt::format("{}: run folder holds an earlier run ({}); accepted: a new or empty folder, "
                                 "or --force to replace that run's files",
                                 path, fmt::join(earlier, ", ")));
  for (const auto& name : earlier) {
    fs::remove_all(fs::path(path) / name, ec);
    if (ec) throw InputError(fmt::format("{}/{}: cannot remove the earlier run's file: {}", path, name, ec.message()));
  }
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

RunFolder RunFolder::reopen(const std::string& path, const Config& config, bool with_fields) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(path))
    throw InputError(fmt::format("{}: the checkpoint's run folder does not exist; accepted: a checkpoint inside its run folder", path));
  RunFolder rf{path, path + "/fields"};
  std::error_code ec;
  fs::remove(fs::path(path) / "checkpoint.h5.tmp", ec);
  if (with_fields) rf.ensure_fields();
  write_text(rf.file("config.resolved.ini"), config.resolved_ini());
  return rf;
}

void RunFolder::ensure_fields() const {
  std::error_code ec;
  std::filesystem::create_directories(fields, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create folder: {}", fields, ec.message()));
}

}  // namespace vpump
