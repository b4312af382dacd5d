#pragma once
// The command line shared by the solvers (docs/guide.md):
//   PROGRAM CONFIG.ini [--set SECTION.KEY=VALUE]... [--out DIR] [--threads N] [--quiet] [--check] [--force] [--restart CHECKPOINT]
#include <functional>
#include <string>
#include <vector>

namespace vpump {

struct RunOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string out;  // empty: [output] dir
  int threads = 0;  // 0: OpenMP's default
  bool quiet = false;
  bool check = false;  // validate only: build the model and the solver, write nothing
  bool force = false;  // reuse a run folder that holds an earlier run (its run files are removed first)
  std::string restart;  // a checkpoint.h5 to continue from, in its own run folder
};

/// Parses argv, then calls `run`; maps InputError to exit 2, NumericalError to 3,
/// anything else to 1, each with a one-line message on stderr.
int run_main(const std::string& program, const std::string& description, int argc, char** argv,
             const std::function<int(const RunOptions&)>& run);

}  // namespace vpump
