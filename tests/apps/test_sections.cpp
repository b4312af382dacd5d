// The LBM's flux section is measured on the moments the step made where
// needed (LbmSolver::section). That is exact only if each model's
// mark_section_nodes covers every node measure() reads: after steps that
// make the moments where needed only, the section on those moments equals,
// bit for bit, the section on the completed fields.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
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

/// A shipped configuration with overrides, its model and its LBM solver.
template <class Case>
struct LbmCase {
  Config config;
  RunSettings settings;
  Case model;
  LbmSolver<Case> solver;
  LbmCase(const std::string& ini, const std::vector<std::string>& overrides)
      : config(Config::load(vpump::test::shipped(ini), overrides, vpump_schema())),
        settings(RunSettings::from_config(config, "unused")),
        model(config),
        solver(config, settings, model) {}
};

template <class Case>
void expect_partial_sections_exact(const std::string& ini, const std::vector<std::string>& overrides, int steps) {
  LbmCase<Case> c(ini, overrides);
  Case& model = c.model;
  LbmSolver<Case>& solver = c.solver;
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

/// The marks themselves, whatever extra moments the fluid makes: after some
/// steps, every node mark_section_nodes leaves unmarked is set to NaN in a
/// copy of the fields, and the section measured on the copy must be the
/// section on the fields, bit for bit (a node read but not marked would make
/// it NaN).
template <class Case>
void expect_marks_cover_the_section(const std::string& ini, const std::vector<std::string>& overrides, int steps) {
  LbmCase<Case> c(ini, overrides);
  Case& model = c.model;
  LbmSolver<Case>& solver = c.solver;
  for (int n = 0; n < steps; ++n) solver.step(true);
  const auto& f = solver.fluid();
  const auto& g = f.grid();
  std::vector<std::uint8_t> mask(g.storage_size(), 0);
  model.mark_section_nodes(g, mask);
  std::vector<double> u(f.velocity().component(Case::flux_axis), f.velocity().component(Case::flux_axis) + g.storage_size());
  std::vector<double> rho(f.density().component(0), f.density().component(0) + g.storage_size());
  const auto& X = model.structure().position;
  const auto exact = model.measure(X, g, u.data(), rho.data(), {}, {});
  std::size_t marked = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    marked += mask[i];
    if (!mask[i]) u[i] = rho[i] = std::numeric_limits<double>::quiet_NaN();
  }
  ASSERT_GT(marked, 0u);
  ASSERT_LT(marked, mask.size()) << "every node marked: the test would prove nothing";
  const auto poisoned = model.measure(X, g, u.data(), rho.data(), {}, {});
  ASSERT_EQ(std::memcmp(&poisoned, &exact, sizeof exact), 0)
      << Case::name << ": the section read a node it did not mark (flux " << poisoned.flux << ", " << exact.flux
      << " on the whole fields)";
  EXPECT_NE(exact.flux, 0.0) << "the fluid did move through the section";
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

// The same property on the marks alone: in 3D the fluid makes whole x rows,
// and every row through the loop's disk also crosses the tube's wall, whose
// stencils' nodes are needed anyway, so the test above cannot see a missing
// section mark there; this one can.
TEST(LbmSection, MarkedNodesCoverWhatTheSectionReads) {
  const double h = 20.0 / 256;
  for (int k = 0; k < 4; ++k) {
    const std::string x = fmt::format("diagnostics.flux_x={:.17g}", 12.0 + (k + 0.37) * h);
    expect_marks_cover_the_section<Tank2DCase>("tank2d.ini", {"domain.cells=256 64", "pump.frequency=5", x}, 60);
  }
  expect_marks_cover_the_section<Loop3DCase>("loop3d.ini", {"domain.cells=16 63 32", "loop3d.box=4 15.75 8"}, 60);
  expect_marks_cover_the_section<Loop3DCase>("loop3d.ini", {"domain.cells=16 64 32"}, 60);
}
