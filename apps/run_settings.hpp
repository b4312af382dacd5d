#pragma once
// What both solvers read from the configuration for any model, validated
// before any file is written (docs/configuration.md).
#include <string>

#include <fmt/format.h>

#include "apps/run_folder.hpp"
#include "core/config.hpp"
#include "ib/kernels.hpp"

namespace vpump {

struct RunSettings {
  double density = 1.0;
  double viscosity = 0.01;
  double t_end = 50.0;
  DeltaKernel kernel;
  double sample_interval = 0.001;
  long loop_periods = 5;
  long loop_bins = 100;
  long check_interval = 10;
  double field_interval = 0.0;
  double checkpoint_interval = 0.0;
  std::string out;

  /// Either solver's step, derived or given, must fit in the run.
  void check_dt(const Config& c, double dt) const {
    if (dt > t_end) c.reject("time.dt", fmt::format("a step no longer than time.t_end = {} s", t_end));
  }

  static RunSettings from_config(Config& c, const std::string& out_option) {
    RunSettings s;
    s.density = c.positive("fluid.density");
    s.viscosity = c.positive("fluid.viscosity");
    s.t_end = c.positive("time.t_end");
    s.kernel = make_kernel(c.choice("ib.kernel", kernel_names()));
    s.sample_interval = c.positive("diagnostics.sample_interval");
    s.loop_periods = c.integer("diagnostics.loop_periods");
    if (s.loop_periods < 1 || s.loop_periods > 10000) c.reject("diagnostics.loop_periods", "a whole number of periods in [1, 10000]");
    s.loop_bins = c.integer("diagnostics.loop_bins");
    if (s.loop_bins < 8 || s.loop_bins > 100000) c.reject("diagnostics.loop_bins", "a whole number of bins in [8, 100000]");
    s.check_interval = c.integer("diagnostics.check_interval");
    if (s.check_interval < 1) c.reject("diagnostics.check_interval", "a whole number of steps >= 1");
    s.field_interval = c.real("output.field_interval");
    if (s.field_interval < 0) c.reject("output.field_interval", "0 (no fields) or a positive interval in s");
    s.checkpoint_interval = c.real("output.checkpoint_interval");
    if (s.checkpoint_interval < 0) c.reject("output.checkpoint_interval", "0 (none) or a positive interval in s");
    s.out = run_folder_path(out_option, c);
    return s;
  }
};

}  // namespace vpump
