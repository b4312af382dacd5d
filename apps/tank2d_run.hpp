#pragma once
// vpump_lbm and vpump_spectral on model tank2d: one run loop, diagnostics and
// output (spec/interface.md); the solvers differ only in their coupled step.
#include "apps/cli.hpp"

namespace vpump {

int run_lbm(const RunOptions& options);
int run_spectral(const RunOptions& options);

}  // namespace vpump
