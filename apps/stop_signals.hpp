#pragma once
// SIGINT and SIGTERM during a run: the handler only records the signal; the
// run loop asks at the start of each step and stops cleanly (apps/run.cpp).
namespace vpump {

/// Installs the handlers for one run, and puts the old ones back after it.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// The signal that asked the run to stop, or 0.
  [[nodiscard]] int requested() const;
  /// "SIGINT" or "SIGTERM".
  static const char* name(int signal);

 private:
  void (*old_int_)(int);
  void (*old_term_)(int);
};

}  // namespace vpump
