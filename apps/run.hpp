#pragma once
// vpump_lbm and vpump_spectral: one run loop, diagnostics and output for both
// models (tank2d, loop3d) and both fluids (docs/design.md). The solvers
// differ only in their coupled step; the models only in their structures,
// drive and measurement section.
#include "apps/cli.hpp"

namespace vpump {

int run_lbm(const RunOptions& options);
int run_spectral(const RunOptions& options);

}  // namespace vpump
