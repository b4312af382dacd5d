#pragma once
// The coupled LBM-IB run of model tank2d (spec/model.md §1, §2, §5).
#include "apps/cli.hpp"

namespace vpump {

/// Runs vpump_lbm on a tank2d configuration; returns the exit status.
int run_lbm(const RunOptions& options);

}  // namespace vpump
