#include "apps/summary_builder.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"

namespace vpump {

void NetFlow::save(CheckpointWriter& w) const {
  w.real("run.flux_integral", integral_);
  w.real("run.flux_square_integral", square_integral_);
  w.array("run/period_integral", per_period_);
}

void NetFlow::load(const CheckpointReader& r) {
  integral_ = r.real("run.flux_integral");
  square_integral_ = r.real("run.flux_square_integral");
  const std::vector<double> periods = r.array("run/period_integral");
  if (periods.size() > per_period_.size())
    throw InputError(fmt::format("{}: checkpoint of {} periods, this run has {}", r.path(), periods.size(), per_period_.size()));
  std::copy(periods.begin(), periods.end(), per_period_.begin());
}

// Net flow over the last whole periods. Those are the periodic steady state
// where there is one (analysis/loops.hpp: the longest tail of at least 5
// whole periods whose means all lie within 2% of the run's RMS flux of their
// mean), else the last fifth of the periods (at least one). The uncertainty
// is the standard error of the period means.
NetFlow::LastPeriods NetFlow::summarize(nlohmann::json& summary, long whole, double t) const {
  std::vector<double> period_means;
  for (long p = 0; p < whole; ++p) period_means.push_back(per_period_[p] / period_);
  const double rms_flux = std::sqrt(square_integral_ / t);
  const double tolerance = 0.02 * rms_flux;
  LastPeriods last{steady_state(period_means, tolerance, 5), whole > 0 ? std::max(1L, whole / 5) : 0};
  const auto& steady = last.steady;
  double last_mean = 0.0, last_se = 0.0;
  if (steady) {
    last.used = steady->periods;
    last_mean = steady->mean;
    last_se = steady->uncertainty;
  } else if (last.used > 0) {
    const long used = last.used;
    for (long p = whole - used; p < whole; ++p) last_mean += period_means[p] / used;
    double var = 0.0;
    for (long p = whole - used; p < whole; ++p) var += (period_means[p] - last_mean) * (period_means[p] - last_mean);
    last_se = used > 1 ? std::sqrt(var / (used - 1) / used) : 0.0;
  }
  summary["steady_state"] = {{"reached", steady.has_value()},
                             {"tolerance", tolerance},
                             {"rms_flux", rms_flux},
                             {"first_period", steady ? nlohmann::json(steady->first_period) : nlohmann::json(nullptr)},
                             {"spread", steady ? nlohmann::json(steady->spread) : nlohmann::json(nullptr)}};
  summary["net_flow_last_periods"] = last.used > 0 ? nlohmann::json(last_mean) : nlohmann::json(nullptr);
  summary["net_flow_last_periods_uncertainty"] = last.used > 0 ? nlohmann::json(last_se) : nlohmann::json(nullptr);
  summary["periods_used"] = last.used;
  summary["period_mean_flux"] = period_means;
  return last;
}

namespace {

/// Each section's P, Q and width averaged over the samples in each phase bin
/// that has any, in phase order: [section][bin].
struct PhaseAverages {
  std::vector<double> phase;  // the used bins' midpoints, in periods
  std::vector<std::vector<double>> p, q, a;
};

PhaseAverages phase_average(const LoopSamples& loop, double period, double t0, long periods, long max_bins) {
  const auto& samples = loop.samples;
  const int sections = static_cast<int>(samples.front().size());
  const long per_period = static_cast<long>(samples.size()) / periods;
  const int bins = static_cast<int>(std::min(max_bins, std::max(3L, per_period)));
  std::vector<int> count(bins, 0);
  std::vector<double> P(static_cast<std::size_t>(sections) * bins, 0.0), Q(P.size(), 0.0), A(P.size(), 0.0);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const double phase = (loop.time[s] - t0) / period - std::floor((loop.time[s] - t0) / period + 1e-12);
    const int b = std::min(bins - 1, std::max(0, static_cast<int>(phase * bins)));
    ++count[b];
    for (int k = 0; k < sections; ++k) {
      P[static_cast<std::size_t>(k) * bins + b] += samples[s][k].pressure;
      Q[static_cast<std::size_t>(k) * bins + b] += samples[s][k].flux;
      A[static_cast<std::size_t>(k) * bins + b] += samples[s][k].width;
    }
  }
  PhaseAverages avg{{}, std::vector<std::vector<double>>(sections), {}, {}};
  avg.q = avg.a = avg.p;
  for (int b = 0; b < bins; ++b)
    if (count[b] > 0) avg.phase.push_back((b + 0.5) / bins);
  for (int k = 0; k < sections; ++k)
    for (int b = 0; b < bins; ++b)
      if (count[b] > 0) {
        const std::size_t i = static_cast<std::size_t>(k) * bins + b;
        avg.p[k].push_back(P[i] / count[b]);
        avg.q[k].push_back(Q[i] / count[b]);
        avg.a[k].push_back(A[i] / count[b]);
      }
  return avg;
}

/// Each section's signed area and its Eq. 21 split (NaN where the loop has
/// fewer than 3 bins, the split also where the tube closes).
struct SectionLoops {
  std::vector<double> area, pressure_power, elastic_power;
};

SectionLoops section_loops(const PhaseAverages& avg) {
  const std::size_t sections = avg.p.size();
  SectionLoops l{std::vector<double>(sections), std::vector<double>(sections), std::vector<double>(sections)};
  for (std::size_t k = 0; k < sections; ++k) {
    const auto &p = avg.p[k], &q = avg.q[k], &a = avg.a[k];
    l.area[k] = p.size() >= 3 ? signed_area(p, q) : std::nan("");
    const bool open = p.size() >= 3 && std::all_of(a.begin(), a.end(), [](double v) { return v > 0.0; });
    const PowerSplit split = open ? power_split(p, q, a) : PowerSplit{std::nan(""), std::nan("")};
    l.pressure_power[k] = split.pressure;
    l.elastic_power[k] = split.elastic;
  }
  return l;
}

nlohmann::json finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// The space average over the evenly spaced sections whose loops are open.
nlohmann::json space_average(const SectionLoops& l, int named) {
  double sa = 0.0, sp = 0.0, se = 0.0;
  int n_open = 0;
  for (std::size_t k = named; k < l.area.size(); ++k)
    if (std::isfinite(l.pressure_power[k])) {
      sa += l.area[k];
      sp += l.pressure_power[k];
      se += l.elastic_power[k];
      ++n_open;
    }
  // The sum as well as the mean: the paper's Table 3 "net signed area" is of the sum's size.
  return {{"signed_area", n_open ? finite(sa / n_open) : nlohmann::json(nullptr)},
          {"signed_area_sum", n_open ? finite(sa) : nlohmann::json(nullptr)},
          {"pressure_power", n_open ? finite(sp / n_open) : nlohmann::json(nullptr)},
          {"elastic_power", n_open ? finite(se / n_open) : nlohmann::json(nullptr)},
          {"open_sections", n_open}};
}

/// /loops in series.h5: the evenly spaced sections' areas and splits, and the named sections' loops.
void write_loops(SeriesFile& series, const PhaseAverages& avg, const SectionLoops& l, const LoopSections& sections) {
  const int named = sections.named;
  const std::size_t nb = avg.phase.size();
  auto tail = [&](const std::vector<double>& v) { return std::vector<double>(v.begin() + named, v.end()); };
  series.write_dataset("/loops/phase", {nb}, avg.phase, "1");
  const std::size_t nu = l.area.size() - static_cast<std::size_t>(named);
  series.write_dataset("/loops/x", {nu}, tail(sections.x), "cm");
  series.write_dataset("/loops/signed_area", {nu}, tail(l.area), "dyn/s");
  series.write_dataset("/loops/pressure_power", {nu}, tail(l.pressure_power), "dyn/s");
  series.write_dataset("/loops/elastic_power", {nu}, tail(l.elastic_power), "dyn/s");
  if (named > 0) {
    std::vector<double> named_p, named_q, named_a;
    for (int k = 0; k < named; ++k) {
      named_p.insert(named_p.end(), avg.p[k].begin(), avg.p[k].end());
      named_q.insert(named_q.end(), avg.q[k].begin(), avg.q[k].end());
      named_a.insert(named_a.end(), avg.a[k].begin(), avg.a[k].end());
    }
    const std::size_t nn = static_cast<std::size_t>(named);
    series.write_dataset("/loops/named_pressure", {nn, nb}, named_p, "dyn/cm^2");
    series.write_dataset("/loops/named_flux", {nn, nb}, named_q, sections.flux_units);
    series.write_dataset("/loops/named_width", {nn, nb}, named_a, "cm");
    series.write_dataset("/loops/named_signed_area", {nn}, std::vector<double>(l.area.begin(), l.area.begin() + named),
                         "dyn/s");
  }
  series.flush();
}

}  // namespace

// Phase averaging over several periods is the deliberate treatment of the
// LBM's acoustic waves: they are not locked to the drive, so they average
// out, while the periodic response is kept (docs/model.md §4).
nlohmann::json loop_summary(const LoopSamples& samples, const LoopSections& sections, double period,
                            const LoopWindow& window, long max_bins, bool steady, SeriesFile& series) {
  if (samples.samples.empty() || samples.samples.front().empty() || window.periods < 1) return nullptr;
  const PhaseAverages avg = phase_average(samples, period, window.t0, window.periods, max_bins);
  const SectionLoops l = section_loops(avg);
  const int named = sections.named, all = static_cast<int>(avg.p.size());
  nlohmann::json j = {{"periods", window.periods},
                      {"first_period", static_cast<long>(std::llround(window.t0 / period))},
                      {"bins", static_cast<int>(avg.phase.size())},
                      {"steady", steady},
                      {"sections", all - named}};
  j["space_average"] = space_average(l, named);
  nlohmann::json list = nlohmann::json::array();
  for (int k = 0; k < named; ++k)
    list.push_back({{"x", sections.x[k]}, {"signed_area", finite(l.area[k])},
                    {"pressure_power", finite(l.pressure_power[k])}, {"elastic_power", finite(l.elastic_power[k])}});
  j["named"] = list;
  write_loops(series, avg, l, sections);
  return j;
}

}  // namespace vpump
