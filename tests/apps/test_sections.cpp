// The LBM's flux section is measured on the moments the step made where
// needed (LbmSolver::section). That is exact only if each model's
// mark_section_nodes covers every node measure() reads: after steps that
// make the moments where needed only, the section on those moments equals,
// bit for bit, the section on the completed fields.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "apps/app_test_util.hpp"
#include "apps/lbm_solver.hpp"
#include "apps/loop3d_case.hpp"
#include "apps/run_settings.hpp"
#include "apps/schema.hpp"
#include "apps/spectral_solver.hpp"
#include "apps/tank2d_case.hpp"

using namespace vpump;

// The models and solvers satisfy the concepts the run loop is written
// against; a capability a model lacks is absent, not a stub.
static_assert(Model<Tank2DCase> && Model<Loop3DCase>);
static_assert(HasTubeSections<Tank2DCase> && !HasTubeSections<Loop3DCase>);
static_assert(HasCheckpointState<Loop3DCase> && !HasCheckpointState<Tank2DCase>);
static_assert(Solver<LbmSolver<Tank2DCase>, Tank2DCase> && Solver<LbmSolver<Loop3DCase>, Loop3DCase>);
static_assert(Solver<SpectralSolver<Tank2DCase>, Tank2DCase> && Solver<SpectralSolver<Loop3DCase>, Loop3DCase>);
static_assert(MeasuresTubeSections<LbmSolver<Tank2DCase>, Tank2DCase> &&
              !MeasuresTubeSections<LbmSolver<Loop3DCase>, Loop3DCase>);

namespace {

template <class Case>
void expect_partial_sections_exact(const std::string& ini, const std::vector<std::string>& overrides, int steps) {
  Config config = Config::load(vpump::test::shipped(ini), overrides, vpump_schema());
  const RunSettings settings = RunSettings::from_config(config, "unused");
  Case model(config);
  LbmSolver<Case> solver(config, settings, model);
  const auto& f = solver.fluid();
  const auto& X = model.structure().position;
  double largest = 0.0;
  for (int n = 1; n <= steps; ++n) {
    solver.step(false);
    if (n % 5 != 0) continue;  // stale moments away from the needed nodes, 5 steps old
    const auto partial = model.measure(X, f.grid(), f.velocity_where_needed().component(Case::flux_axis),
                                       f.density_where_needed().component(0), {}, {});
    const auto full = model.measure(X, f.grid(), f.velocity().component(Case::flux_axis), f.density().component(0), {}, {});
    ASSERT_EQ(std::memcmp(&partial, &full, sizeof partial), 0)
        << Case::name << " step " << n << ": flux " << partial.flux << " on the needed moments, " << full.flux
        << " on the completed fields";
    largest = std::max(largest, std::abs(full.flux));
  }
  EXPECT_GT(largest, 0.0) << "the fluid did move through the section";
}

}  // namespace

// The fluid may make the moments of a few nodes more than it is asked for
// (whole SIMD blocks along x): the section is put at eight successive node
// columns, each time off the nodes, so that the columns it reads meet the
// blocks' edges every way.
TEST(LbmSection, Tank2DSectionReadsOnlyTheNodesItMarks) {
  const double h = 20.0 / 256;
  for (int k = 0; k < 8; ++k) {
    const std::string x = fmt::format("diagnostics.flux_x={:.17g}", 12.0 + (k + 0.37) * h);
    expect_partial_sections_exact<Tank2DCase>("tank2d.ini", {"domain.cells=256 64", "pump.frequency=5", x}, 100);
  }
}

// An odd number of cells along y puts the disk (the rigid tube's middle) half
// way between two node planes, where the tricubic samples read all four.
TEST(LbmSection, Loop3DSectionReadsOnlyTheNodesItMarks) {
  expect_partial_sections_exact<Loop3DCase>("loop3d.ini", {"domain.cells=16 63 32", "loop3d.box=4 15.75 8"}, 100);
}
