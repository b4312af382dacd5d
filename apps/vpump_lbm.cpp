// vpump_lbm: the lattice-Boltzmann IB solver (docs/guide.md).
#include "apps/processes.hpp"
#include "apps/run.hpp"

int main(int argc, char** argv) {
  const vpump::Processes processes(argc, argv);
  return vpump::run_main("vpump_lbm", "vpump: valveless pumping with the lattice-Boltzmann immersed boundary method", argc,
                         argv, vpump::run_lbm);
}
