#pragma once
// The arrays that make up a solver's state, named, for checkpoint and restart
// (output/checkpoint.hpp). Each solver lists exactly what its next step reads;
// everything else it recomputes. Writing these arrays and reading them back
// into a solver built from the same configuration continues the run bit for bit.
#include <cstddef>
#include <string>
#include <vector>

namespace vpump {

struct StateArray {
  std::string name;
  double* data = nullptr;
  std::size_t size = 0;  // doubles
};

using StateArrays = std::vector<StateArray>;

}  // namespace vpump
