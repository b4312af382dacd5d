#include "apps/checkpointer.hpp"

#include <cstdint>
#include <cstdlib>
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

/// Whether this run's time.t_end (`now`) extends the checkpoint's (`then`):
/// later is accepted, the same too (false), earlier refused.
bool extends_t_end(const CheckpointReader& r, const std::string& then, const std::string& now) {
  if (then == now) return false;
  char* end_then = nullptr;
  char* end_now = nullptr;
  const double t_then = std::strtod(then.c_str(), &end_then), t_now = std::strtod(now.c_str(), &end_now);
  if (*end_then == '\0' && *end_now == '\0' && t_now >= t_then) return t_now > t_then;
  refuse(r, fmt::format("written with time.t_end = {}, this run has {}", then, now),
         fmt::format("time.t_end = {} or later (a restart may extend its run, not shorten it)", then));
}

/// Whether the run extends the checkpoint's: every key but [output] the same, time.t_end possibly later.
bool check_config(const CheckpointReader& r, const Config& config) {
  std::map<std::string, std::string> written;
  std::istringstream lines(r.text("config"));
  for (std::string line; std::getline(lines, line);) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) written[line.substr(0, eq)] = line.substr(eq + 3);
  }
  bool extends = false;
  for (const auto& [key, value] : config.entries()) {
    if (key.rfind("output.", 0) == 0) continue;
    const auto it = written.find(key);
    const std::string then = it == written.end() ? "(absent)" : it->second;
    if (key == "time.t_end" && it != written.end()) {
      extends = extends_t_end(r, then, value);
    } else if (then != value) {
      refuse(r, fmt::format("written with {} = {}, this run has {}", key, then, value),
             "the checkpoint's own configuration (its run's config.resolved.ini; only [output] keys may differ, "
             "and time.t_end may be later)");
    }
  }
  return extends;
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
  restart.extends = check_config(r, config);
  restart.folder = restart_folder(options);
  restart.first_step = r.integer("step");
  if (restart.first_step < 0 || restart.first_step > steps)
    throw InputError(fmt::format("{}: checkpoint at step {}, outside this run's 0 to {} steps", options.restart,
                                 restart.first_step, steps));
  // Everything is checked before the run folder is touched.
  r.verify();
  // An extended run resumes the series without the old last step's own sample, which a longer run never took.
  restart.rows = static_cast<std::uint64_t>(r.integer(restart.extends ? "unforced.series.rows" : "series.rows"));
  check_resumable((std::filesystem::path(restart.folder) / "series.h5").string(), series_datasets, restart.rows);
  return restart;
}

}  // namespace vpump
