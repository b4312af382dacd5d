// vpump_spectral: Peskin's FFT-based IB method, the reference solver (docs/guide.md).
#include "apps/processes.hpp"
#include "apps/run.hpp"

int main(int argc, char** argv) {
  const vpump::Processes processes(argc, argv);
  return vpump::run_main("vpump_spectral", "vpump: valveless pumping with the spectral (FFT) immersed boundary method",
                         argc, argv, vpump::run_spectral);
}
