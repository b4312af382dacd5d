#include "apps/stop_signals.hpp"

#include <csignal>

namespace vpump {

namespace {
volatile std::sig_atomic_t stop_signal = 0;
extern "C" void record_stop_signal(int sig) { stop_signal = sig; }
}  // namespace

StopSignals::StopSignals() {
  stop_signal = 0;
  old_int_ = std::signal(SIGINT, record_stop_signal);
  old_term_ = std::signal(SIGTERM, record_stop_signal);
}

StopSignals::~StopSignals() {
  std::signal(SIGINT, old_int_);
  std::signal(SIGTERM, old_term_);
}

int StopSignals::requested() const { return stop_signal; }

const char* StopSignals::name(int signal) { return signal == SIGINT ? "SIGINT" : "SIGTERM"; }

}  // namespace vpump
