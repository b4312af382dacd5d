#include "ib/forces.hpp"

namespace vpump {

template <int D>
void add_tether_force(const Structure<D>& s, Points<D>& F) {
  F.array() += (s.target - s.position).array().rowwise() * s.tether.transpose().array();
}

namespace {
/// S += -dE_stretch/dX: each link's pull T tau to its first point, minus it
/// to its second. Serial over links, in link order.
template <int D>
void add_stretch_gradient(const Structure<D>& s, Points<D>& S) {
  for (const Link& l : s.links) {
    const Eigen::Matrix<double, D, 1> dx = s.position.col(l.j) - s.position.col(l.i);
    const double len = dx.norm();
    if (len == 0.0) continue;
    const double tension = l.stiffness * (len / l.rest - 1.0);
    const Eigen::Matrix<double, D, 1> pull = tension / len * dx;  // T tau
    S.col(l.i) += pull;
    S.col(l.j) -= pull;
  }
}

/// S += -dE_bend/dX: dE/dX_i = dE/dX_k = g, dE/dX_j = -2 g, with g = c (the
/// second-difference excess). In bend order.
template <int D>
void add_bend_gradient(const Structure<D>& s, Points<D>& S) {
  for (std::size_t b = 0; b < s.bends.size(); ++b) {
    const Bend& n = s.bends[b];
    const Eigen::Matrix<double, D, 1> g =
        n.stiffness * (s.position.col(n.i) - 2.0 * s.position.col(n.j) + s.position.col(n.k) -
                       s.bend_rest.col(static_cast<Eigen::Index>(b)));
    S.col(n.i) -= g;
    S.col(n.j) += 2.0 * g;
    S.col(n.k) -= g;
  }
}

/// F += S / dA, point by point.
template <int D>
void add_per_measure(const Structure<D>& s, const Points<D>& S, Points<D>& F) {
  F.array() += S.array().rowwise() / s.measure.transpose().array();
}
}  // namespace

template <int D>
void add_stretch_force(const Structure<D>& s, Points<D>& F) {
  Points<D> S = Points<D>::Zero(D, s.size());
  add_stretch_gradient(s, S);
  add_per_measure(s, S, F);
}

template <int D>
void add_bend_force(const Structure<D>& s, Points<D>& F) {
  Points<D> S = Points<D>::Zero(D, s.size());
  add_bend_gradient(s, S);
  add_per_measure(s, S, F);
}

template <int D>
void compute_forces(const Structure<D>& s, Points<D>& F) {
  // The gradient of the stretching and bending energies summed first, then
  // divided by the point's measure once (not once per link and bend).
  F.setZero(D, s.size());
  add_tether_force(s, F);
  Points<D> S = Points<D>::Zero(D, s.size());
  add_stretch_gradient(s, S);
  if (!s.bends.empty()) add_bend_gradient(s, S);
  add_per_measure(s, S, F);
}

template <int D>
double tether_energy(const Structure<D>& s) {
  return 0.5 * ((s.target - s.position).colwise().squaredNorm().transpose().array() * s.tether.array() *
                s.measure.array())
                   .sum();
}

template <int D>
double stretch_energy(const Structure<D>& s) {
  double e = 0.0;
  for (const Link& l : s.links) {
    const double strain = (s.position.col(l.j) - s.position.col(l.i)).norm() / l.rest - 1.0;
    e += 0.5 * l.stiffness * l.rest * strain * strain;
  }
  return e;
}

template <int D>
double bend_energy(const Structure<D>& s) {
  double e = 0.0;
  for (std::size_t b = 0; b < s.bends.size(); ++b) {
    const Bend& n = s.bends[b];
    e += 0.5 * n.stiffness *
         (s.position.col(n.i) - 2.0 * s.position.col(n.j) + s.position.col(n.k) -
          s.bend_rest.col(static_cast<Eigen::Index>(b)))
             .squaredNorm();
  }
  return e;
}

#define VPUMP_INSTANTIATE(D)                                        \
  template void add_tether_force<D>(const Structure<D>&, Points<D>&);  \
  template void add_stretch_force<D>(const Structure<D>&, Points<D>&); \
  template void compute_forces<D>(const Structure<D>&, Points<D>&);    \
  template double tether_energy<D>(const Structure<D>&);             \
  template double stretch_energy<D>(const Structure<D>&);            \
  template void add_bend_force<D>(const Structure<D>&, Points<D>&);   \
  template double bend_energy<D>(const Structure<D>&);
VPUMP_INSTANTIATE(2)
VPUMP_INSTANTIATE(3)
#undef VPUMP_INSTANTIATE

}  // namespace vpump
