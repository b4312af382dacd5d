#pragma once
// What the run loop (apps/run.cpp) asks of a model and of a solver, as
// concepts. A model (Tank2DCase, Loop3DCase) is the structure, its drive and
// its measurement section; a solver (LbmSolver, SpectralSolver) is the coupled
// fluid on the model's grid. What only some models have is a concept of its
// own (HasTubeSections, HasCheckpointState), checked at compile time: a model
// without it has no such members at all.
#include <array>
#include <concepts>
#include <cstdint>
#include <ranges>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "core/grid.hpp"
#include "core/state.hpp"
#include "geometry/pump.hpp"
#include "geometry/structure.hpp"
#include "output/series.hpp"

namespace vpump {

/// A double with all 17 significant digits, as config.resolved.ini records derived values.
inline std::string exact(double v) { return fmt::format("{:.17g}", v); }

/// Points interleaved as VTK wants them (3 per point, z = 0 in 2D).
template <int D>
std::vector<double> vtk_points(const Points<D>& X) {
  std::vector<double> pts(3 * X.cols(), 0.0);
  for (int k = 0; k < X.cols(); ++k)
    for (int d = 0; d < D; ++d) pts[3 * k + d] = X(d, k);
  return pts;
}

/// A value a checkpoint carries under `name`, and where it lives.
struct CheckpointScalar {
  const char* name;
  double* value;
};

/// Q, P and the tube's width at one of its cross-sections, in the fields' units.
struct TubeSample {
  double flux = 0.0;
  double pressure = 0.0;
  double width = 0.0;
};

/// A state in physical units at the nodes: what pictures and failure dumps show.
template <int D>
struct Snapshot {
  VectorField<D> u;  // cm/s
  ScalarField<D> p;  // dyn/cm^2
  Points<D> X;
  double t = 0.0;
};

/// One measurement at a model's flux section: at least Q and P (the solvers
/// scale those two to physical units), and what else the model records.
template <class S>
concept FluxSample = requires(S s) {
  { s.flux } -> std::convertible_to<double>;
  { s.pressure } -> std::convertible_to<double>;
};

/// A model: its grid and structure, the drive of the tether targets, and the
/// flux section measured at every step; the series.h5 row of a sample, its
/// attributes and summary entries, and the markers' VTK file.
template <class M>
concept Model = requires(M& m, const M& cm, const Grid<M::D>& g, std::vector<std::uint8_t>& mask, const Points<M::D>& X,
                         const double* field, const std::array<double, M::D>& offset,
                         const typename M::Sample& s, SeriesFile& series, nlohmann::json& j, const std::string& path) {
  requires FluxSample<typename M::Sample>;
  typename M::Lattice;
  { M::name } -> std::convertible_to<const char*>;
  { M::flux_axis } -> std::convertible_to<int>;
  { M::spectral_dt } -> std::convertible_to<double>;
  { m.grid() } -> std::same_as<Grid<M::D>&>;
  { m.structure() } -> std::same_as<Structure<M::D>&>;
  { cm.timing() } -> std::same_as<const PumpTiming&>;
  { m.drive() } -> std::same_as<TargetUpdate<M::D>>;
  { cm.describe() } -> std::same_as<std::string>;
  cm.mark_section_nodes(g, mask);  // every node measure() reads on node fields
  { cm.measure(X, g, field, field, offset, offset) } -> std::same_as<typename M::Sample>;
  { M::columns() } -> std::same_as<std::vector<std::string>>;
  { M::units() } -> std::same_as<std::vector<std::string>>;
  { m.row(0.0, s, X) } -> std::same_as<std::vector<double>>;
  cm.attributes(series);
  cm.summarize(j);
  cm.write_markers(path, X);
};

/// A model with cross-sections along its tube: the named ones (recorded at
/// every sample, in /sections) and the evenly spaced ones of the loops
/// (recorded over the last periods), numbered in that order.
template <class M>
concept HasTubeSections = Model<M> && requires(const M& m, int k, const Points<M::D>& X, const Grid<M::D>& g,
                                               const double* field, const std::array<double, M::D>& offset,
                                               std::vector<TubeSample>& out) {
  { m.named_sections() } -> std::same_as<int>;
  { m.loop_sections() } -> std::same_as<int>;
  { m.section_position(k) } -> std::same_as<double>;
  m.measure_sections(k, k, X, g, field, field, offset, offset, out);
  { M::section_units } -> std::convertible_to<const char*>;
};

/// Something that accumulates statistics over the samples, which a
/// checkpoint must carry for a restart to continue them.
template <class T>
concept HasCheckpointState = requires(T& t) {
  requires std::convertible_to<std::ranges::range_value_t<decltype(t.checkpoint_scalars())>, CheckpointScalar>;
};

/// A solver of model M: the coupled step; the flux section measured on its
/// fields in physical units; its guard (finiteness and its stability number:
/// Mach or CFL), which throws NumericalError; node fields in physical units;
/// its summary entries; and what a checkpoint needs to continue it.
template <class S, class M>
concept Solver = Model<M> && HasCheckpointState<S> &&
                 requires(S& s, const S& cs, const M& model, const Points<M::D>& X, Snapshot<M::D>& snapshot,
                          nlohmann::json& j) {
                   { S::name } -> std::convertible_to<const char*>;
                   { S::program } -> std::convertible_to<const char*>;
                   { cs.dt() } -> std::same_as<double>;
                   s.step(true);  // whether anything but section() reads the fields after the step
                   { cs.time() } -> std::same_as<double>;
                   { cs.ib_seconds() } -> std::same_as<double>;
                   { cs.describe() } -> std::same_as<std::string>;
                   { s.section(model, X) } -> std::same_as<typename M::Sample>;
                   s.check();
                   s.snapshot(snapshot);
                   cs.summarize(j);
                   cs.summarize_failure(j);
                   { s.state() } -> std::same_as<StateArrays>;
                   s.restored(0L, 0.0);  // after the state arrays and the structure were read back
                 };

/// A solver that measures a model's tube sections (physical units).
template <class S, class M>
concept MeasuresTubeSections = Solver<S, M> && HasTubeSections<M> &&
                               requires(S& s, const M& model, const Points<M::D>& X, std::vector<TubeSample>& out) {
                                 s.sections(model, X, 0, 0, out);
                               };

}  // namespace vpump
