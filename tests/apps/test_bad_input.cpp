// Bad input (docs/guide.md, exit status): exit 2, one line naming the key or
// file and what is accepted, and nothing written.
#include <gtest/gtest.h>

#include <fstream>

#include "apps/app_test_util.hpp"

using namespace vpump::test;

struct BadInput {
  std::string name;
  std::string args;      // after the config
  std::string expected;  // in the message
};

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, ExitsWithStatus2AndWritesNothing) {
  const auto& c = GetParam();
  const auto out = scratch_dir("bad_" + c.name);
  const auto o = run_command(shipped("tank2d.ini") + " " + c.args + " --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << "wrote " << out;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadInputTest,
    ::testing::Values(
        BadInput{"unknown_key_set", "--set pump.freq=1", "unknown key 'freq' in [pump]"},
        BadInput{"unknown_section_set", "--set pumps.frequency=1", "unknown section [pumps]"},
        BadInput{"malformed_number", "--set pump.frequency=1.0.5", "pump.frequency = '1.0.5' is invalid"},
        BadInput{"nan", "--set pump.amplitude=nan", "pump.amplitude = 'nan' is invalid"},
        BadInput{"zero_cells", "--set 'domain.cells=0 128'", "domain.cells"},
        BadInput{"negative_cells", "--set 'domain.cells=512 -128'", "domain.cells"},
        BadInput{"one_cell_count", "--set domain.cells=512", "domain.cells"},
        BadInput{"zero_t_end", "--set time.t_end=0", "time.t_end = '0' is invalid; accepted: a positive"},
        BadInput{"negative_frequency", "--set pump.frequency=-2", "pump.frequency = '-2' is invalid"},
        BadInput{"zero_frequency", "--set pump.frequency=0", "pump.frequency"},
        BadInput{"duty_zero", "--set pump.duty=0", "pump.duty = '0' is invalid; accepted: a number in (0, 1]"},
        BadInput{"duty_above_one", "--set pump.duty=1.5", "pump.duty"},
        BadInput{"amplitude_above_radius", "--set pump.amplitude=0.6", "the tube radius"},
        BadInput{"pump_empty", "--set pump.start=0.3 --set pump.end=0.3", "pump.end"},
        BadInput{"pump_reversed", "--set pump.start=0.5 --set pump.end=0.25", "must not be empty or reversed"},
        BadInput{"pump_outside", "--set pump.end=1.2", "pump.end = '1.2' is invalid"},
        BadInput{"pump_negative", "--set pump.start=-0.1", "pump.start"},
        BadInput{"unknown_kernel", "--set ib.kernel=gauss", "accepted: one of cosine4, peskin4, roma3, linear2"},
        BadInput{"unknown_collision", "--set lbm.collision=mrt", "accepted: one of bgk, trt, regularized"},
        BadInput{"unknown_model", "--set model.name=tank3d", "model.name"},
        BadInput{"negative_sections", "--set diagnostics.sections=-1", "diagnostics.sections"},
        BadInput{"too_few_loop_bins", "--set diagnostics.loop_bins=2", "accepted: a whole number of bins in [8, 100000]"},
        BadInput{"zero_loop_periods", "--set diagnostics.loop_periods=0", "diagnostics.loop_periods"},
        BadInput{"unknown_scaling", "--set lbm.scaling=viscous", "accepted: one of acoustic, diffusive"},
        BadInput{"zero_reference_nx", "--set lbm.scaling=diffusive --set lbm.reference_nx=0", "lbm.reference_nx"},
        BadInput{"three_insets", "--set 'tank2d.tank_inset=0.5 0.5 0.5'", "tank2d.tank_inset"},
        BadInput{"inset_past_the_tube", "--set 'tank2d.tank_inset=0.5 2.1'", "strictly inside the tank"},
        BadInput{"bad_threads", "--threads 0", "command line"},
        BadInput{"unknown_option", "--frobnicate", "command line"}),
    [](const auto& info) { return info.param.name; });

TEST(BadInput, MissingFileIsNamed) {
  const auto out = scratch_dir("missing_file");
  const auto o = run_command("/nonexistent/tank.ini --out " + out.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("/nonexistent/tank.ini: cannot open"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(BadInput, UnknownKeyInTheFileNamesTheLine) {
  const auto dir = scratch_dir("file_key");
  std::filesystem::create_directories(dir);
  const auto ini = dir / "bad.ini";
  std::ofstream(ini) << "[model]\nname = tank2d\n[pump]\nfrequncy = 2\n";
  const auto out = dir / "run";
  const auto o = run_command(ini.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("bad.ini:4: unknown key 'frequncy' in [pump]; accepted keys: frequency"), std::string::npos)
      << o.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(BadInput, SpectralSolverSharesTheContract) {
  const auto out = scratch_dir("spectral_bad");
  for (const std::string args : {"--set pump.freq=1", "--set 'domain.cells=132 33'", "--set spectral.cfl_limit=-1"}) {
    const auto o = run_command(shipped("tank2d.ini") + " " + args + " --out " + out.string(), VPUMP_SPECTRAL_EXE);
    EXPECT_EQ(o.status, 2) << args << ": " << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

TEST(BadInput, Loop3DKeysAreCheckedByBothSolvers) {
  const auto out = scratch_dir("loop3d_bad");
  const std::pair<std::string, std::string> cases[] = {
      {"--set 'domain.cells=32 128'", "three positive integers (nx ny nz) for loop3d"},
      {"--set 'domain.cells=32 128 32'", "cubic meshes"},
      {"--set loop3d.tube_radius=1.9", "loop3d.tube_radius = '1.9' is invalid; accepted: a radius in (0,"},
      {"--set pump.amplitude=0.9", "the tube radius"},
      {"--set loop3d.bend=-1", "loop3d.bend"},
      {"--set 'loop3d.box=4 16'", "three positive lengths"},
  };
  for (const auto& exe : {std::string(VPUMP_LBM_EXE), std::string(VPUMP_SPECTRAL_EXE)})
    for (const auto& [args, expected] : cases) {
      const auto o = run_command(shipped("loop3d.ini") + " " + args + " --out " + out.string(), exe);
      EXPECT_EQ(o.status, 2) << args << ": " << o.err;
      EXPECT_NE(o.err.find(expected), std::string::npos) << args << ": " << o.err;
      EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
      EXPECT_FALSE(std::filesystem::exists(out));
    }
  const auto o = run_command(shipped("loop3d.ini") + " --set 'domain.cells=33 132 66' --out " + out.string(),
                             VPUMP_SPECTRAL_EXE);
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("even cell counts"), std::string::npos) << o.err;
}
