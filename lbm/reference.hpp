#pragma once
// The plain lattice-Boltzmann step, to be read next to a textbook (Krüger et
// al. 2017, "The Lattice Boltzmann Method", ch. 3 and 6; docs/model.md):
//
//   moments    rho = sum_q f_q,  u = (sum_q f_q c_q + F/2) / rho   (Guo's velocity)
//   collision  f*_q = C(f, rho, u, F)_q, the policies of lbm/collision.hpp
//              (BGK, TRT, regularised, each with Guo's forcing)
//   streaming  f_q(x + c_q, t + 1) = f*_q(x, t), periodic
//
// one node at a time, every lattice sum a loop over the Q velocities in q
// order, and the streaming a push into a second population array. This is
// the oracle the fast kernels (lbm/node.hpp, lbm/aa_sweep.hpp,
// lbm/moments_sweep.hpp) are tested against; it shares no code with them.
//
// Populations: Q arrays of grid.storage_size() doubles, population q of the
// node at storage index idx at f[q * stride + idx] (stride >= storage_size()),
// in the natural layout: slot q of node x holds the population q at x.
#include <array>
#include <cstddef>

#include "core/grid.hpp"
#include "lbm/collision.hpp"
#include "lbm/lattice.hpp"

namespace vpump::lbm::reference {

/// One collision and streaming of every node: f_next = the streamed
/// post-collision populations of f, with the force density `force` (lattice
/// units). C is one of the policies of lbm/collision.hpp. Each destination
/// is written by one node, so the result does not depend on the thread count.
template <class L, class C>
void collide_stream(const Grid<L::D>& grid, const C& collision, const VectorField<L::D>& force, const double* f,
                    double* f_next, std::size_t stride);

/// rho and the Guo velocity at every node of the populations f, with the
/// force density `force` the step used.
template <class L>
void moments(const Grid<L::D>& grid, const VectorField<L::D>& force, const double* f, std::size_t stride,
             ScalarField<L::D>& rho, VectorField<L::D>& u);

}  // namespace vpump::lbm::reference
