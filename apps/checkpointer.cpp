#include "apps/checkpointer.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "output/series.hpp"

namespace vpump {

std::string config_lines(const Config& c) {
  std::string out;
  for (const auto& [key, value] : c.entries()) out += key + " = " + value + "\n";
  return out;
}

namespace {

[[noreturn]] void refuse(const CheckpointReader& r, const std::string& what, const std::string& accepted) {
  throw InputError(fmt::format("{}: checkpoint {}; accepted: {}", r.path(), what, accepted));
}

void check_identity(const CheckpointReader& r, const CheckpointIdentity& run) {
  const std::string solver = r.text("solver"), name = r.text("model");
  if (solver != run.solver)
    refuse(r, fmt::format("of the {} solver, this is {}", solver, run.program), fmt::format("a checkpoint of {}", run.program));
  if (name != run.model)
    refuse(r, fmt::format("of model {}, this run is {}", name, run.model), fmt::format("a {} checkpoint", run.model));
  if (r.text("grid.cells") != run.cells)
    refuse(r, fmt::format("on grid {}, this run's is {}", r.text("grid.cells"), run.cells), "a checkpoint of this grid");
  if (r.integer("structure.markers") != run.markers)
    refuse(r, fmt::format("with {} markers, this run has {}", r.integer("structure.markers"), run.markers),
           "a checkpoint of this structure");
}

void check_config(const CheckpointReader& r, const Config& config) {
  std::map<std::string, std::string> written;
  std::istringstream lines(r.text("config"));
  for (std::string line; std::getline(lines, line);) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) written[line.substr(0, eq)] = line.substr(eq + 3);
  }
  for (const auto& [key, value] : config.entries()) {
    if (key.rfind("output.", 0) == 0) continue;
    const auto it = written.find(key);
    const std::string then = it == written.end() ? "(absent)" : it->second;
    if (then != value)
      refuse(r, fmt::format("written with {} = {}, this run has {}", key, then, value),
             "the checkpoint's own configuration (its run's config.resolved.ini; only [output] keys may differ)");
  }
}

/// A restart continues the checkpoint's run in the checkpoint's own folder.
std::string restart_folder(const RunOptions& options) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(options.restart).parent_path();
  const std::string folder = parent.empty() ? std::string(".") : parent.string();
  std::error_code ec;
  if (!options.out.empty() && !fs::equivalent(options.out, folder, ec))
    throw InputError(fmt::format("--out {}: a restart continues in the checkpoint's run folder {}; accepted: that "
                                 "folder, or no --out",
                                 options.out, folder));
  return folder;
}

}  // namespace

Restart open_restart(const RunOptions& options, const Config& config, const CheckpointIdentity& run, long steps,
                     const std::vector<std::string>& series_datasets) {
  Restart restart{std::make_unique<CheckpointReader>(options.restart), "", 0};
  const CheckpointReader& r = *restart.reader;
  check_identity(r, run);
  check_config(r, config);
  restart.folder = restart_folder(options);
  restart.first_step = r.integer("step");
  if (restart.first_step < 0 || restart.first_step > steps)
    throw InputError(fmt::format("{}: checkpoint at step {}, outside this run's 0 to {} steps", options.restart,
                                 restart.first_step, steps));
  // Everything is checked before the run folder is touched.
  r.verify();
  check_resumable((std::filesystem::path(restart.folder) / "series.h5").string(), series_datasets,
                  static_cast<std::uint64_t>(r.integer("series.rows")));
  return restart;
}

}  // namespace vpump
