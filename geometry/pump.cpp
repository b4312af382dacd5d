// The drive's timing (the time factor of Eqs. 11 and 17) and its [pump] parameters, shared by both models.
#include "geometry/pump.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "core/config.hpp"

namespace vpump {

double PumpTiming::phase(double t) const {
  const double p = period();
  double tau = std::fmod(t, p);
  if (tau < 0) tau += p;
  return tau;
}

double PumpTiming::squeeze(double t) const {
  const double tau = phase(t);
  const double active = duty * period();
  if (tau > active) return 0.0;  // rest phase
  return std::sin(std::numbers::pi * tau / active);
}

PumpParams PumpParams::from_config(const Config& c, double tube_radius, double default_start, double default_end) {
  PumpParams p;
  p.timing.frequency = c.positive("pump.frequency");
  p.timing.duty = c.real_in("pump.duty", 0.0, 1.0);
  p.amplitude = c.real("pump.amplitude");
  if (p.amplitude < 0.0 || p.amplitude > tube_radius)
    c.reject("pump.amplitude", fmt::format("a value in [0, {}] cm, the tube radius", tube_radius));
  p.start = c.is_auto("pump.start") ? default_start : c.real_in("pump.start", 0.0, 1.0, true);
  p.end = c.is_auto("pump.end") ? default_end : c.real_in("pump.end", 0.0, 1.0, true);
  if (!(p.end > p.start))
    c.reject("pump.end", fmt::format("a fraction in (pump.start = {}, 1]: the pumped section must not be empty or reversed",
                                     p.start));
  return p;
}

}  // namespace vpump
