#include "apps/series_recorder.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"

namespace vpump {

LoopWindow::LoopWindow(const RunSettings& s, double period, double dt)
    : whole(static_cast<long>(std::floor(s.t_end / period + 1e-9))),
      periods(std::min<long>(s.loop_periods, whole)),
      t0((whole - periods) * period),
      t1(whole * period),
      every(std::max(1L, static_cast<long>(std::floor(std::min(s.sample_interval, period / (2.0 * s.loop_bins)) / dt)))) {}

void LoopSamples::save(CheckpointWriter& w, int sections) const {
  w.array("run/loop_time", time);
  std::vector<double> flat;
  flat.reserve(samples.size() * 3 * static_cast<std::size_t>(sections));
  for (const auto& row : samples)
    for (const TubeSample& m : row) flat.insert(flat.end(), {m.flux, m.pressure, m.width});
  w.array("run/loop_samples", flat);
}

void LoopSamples::load(const CheckpointReader& r, int sections) {
  time = r.array("run/loop_time");
  const std::vector<double> flat = r.array("run/loop_samples");
  const std::size_t width = 3 * static_cast<std::size_t>(sections);
  if (flat.size() != time.size() * width)
    throw InputError(fmt::format("{}: checkpoint loop samples do not match {} sections", r.path(), sections));
  samples.clear();
  for (std::size_t s = 0; s < time.size(); ++s) {
    std::vector<TubeSample> row(sections);
    for (int k = 0; k < sections; ++k)
      row[k] = {flat[s * width + 3 * k], flat[s * width + 3 * k + 1], flat[s * width + 3 * k + 2]};
    samples.push_back(std::move(row));
  }
}

LoopSamples LoopSamples::within(const LoopWindow& w, double dt) const {
  LoopSamples in;
  for (std::size_t s = 0; s < time.size(); ++s)
    if (w.contains(time[s], dt)) {
      in.time.push_back(time[s]);
      in.samples.push_back(samples[s]);
    }
  return in;
}

void LoopSamples::keep_collected(const LoopWindow& w, double dt) {
  std::size_t kept = 0;
  for (std::size_t s = 0; s < time.size(); ++s)
    if (w.collects(time[s], dt)) {
      if (kept != s) {
        time[kept] = time[s];
        samples[kept] = std::move(samples[s]);
      }
      ++kept;
    }
  time.resize(kept);
  samples.resize(kept);
}

NamedSectionSeries::NamedSectionSeries(SeriesFile& series, const std::vector<double>& x, const char* flux_units,
                                       bool resume) {
  const std::size_t n = x.size();
  series.write_dataset("/sections/x", {n}, x, "cm");
  const char* names[3] = {"/sections/flux", "/sections/pressure", "/sections/width"};
  const char* units[3] = {flux_units, "dyn/cm^2", "cm"};
  for (int m = 0; m < 3; ++m) {
    if (resume) q_p_w_[m] = std::make_unique<MatrixSeries>(series, names[m], n, SeriesFile::Resume{series.rows()});
    else q_p_w_[m] = std::make_unique<MatrixSeries>(series, names[m], n, units[m]);
  }
}

void NamedSectionSeries::append(const std::vector<TubeSample>& now) {
  std::vector<double> q(now.size()), p(now.size()), w(now.size());
  for (std::size_t k = 0; k < now.size(); ++k) {
    q[k] = now[k].flux;
    p[k] = now[k].pressure;
    w[k] = now[k].width;
  }
  q_p_w_[0]->append(q);
  q_p_w_[1]->append(p);
  q_p_w_[2]->append(w);
}

void NamedSectionSeries::flush() {
  for (auto& m : q_p_w_) m->flush();
}

std::vector<std::string> series_datasets(const std::vector<std::string>& columns, bool named_sections) {
  std::vector<std::string> datasets;
  for (const auto& c : columns) datasets.push_back("/" + c);
  if (named_sections)
    for (const char* m : {"/sections/flux", "/sections/pressure", "/sections/width"}) datasets.emplace_back(m);
  return datasets;
}

}  // namespace vpump
