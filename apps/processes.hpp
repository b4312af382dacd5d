#pragma once
// The processes of one program run: one, or the ranks of an MPI job that a
// launcher (mpirun, srun) started. MPI is initialised only under a launcher:
// a run without one is a single process and needs none of MPI (OpenMPI's
// singleton start would cost a helper daemon and a fraction of a second per
// run). Rank 0 alone prints what the program says on stderr, so that a
// message appears once however many ranks say it.
#include <ostream>

namespace vpump {

/// MPI for the lifetime of main(): initialised (threads funnelled through the
/// main thread: OpenMP regions make no MPI calls) when the program was
/// started by an MPI launcher, finalised at the end.
class Processes {
 public:
  Processes(int& argc, char**& argv);
  ~Processes();
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;
};

/// This process's rank and the number of ranks: 0 and 1 without MPI.
[[nodiscard]] int process_rank();
[[nodiscard]] int process_count();

/// std::cerr on rank 0, a stream that drops everything on the other ranks.
[[nodiscard]] std::ostream& diagnostics();

}  // namespace vpump
