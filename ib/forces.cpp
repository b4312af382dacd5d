#include "ib/forces.hpp"

namespace vpump {

template <int D>
void add_tether_force(const Structure<D>& s, Points<D>& F) {
  F.array() += (s.target - s.position).array().rowwise() * s.tether.transpose().array();
}

template <int D>
void add_stretch_force(const Structure<D>& s, Points<D>& F) {
  // Serial over links: each link adds to two points, in a fixed order.
  for (const Link& l : s.links) {
    const Eigen::Matrix<double, D, 1> dx = s.position.col(l.j) - s.position.col(l.i);
    const double len = dx.norm();
    if (len == 0.0) continue;
    const double tension = l.stiffness * (len / l.rest - 1.0);
    const Eigen::Matrix<double, D, 1> pull = tension / len * dx;  // T tau
    F.col(l.i) += pull / s.measure(l.i);
    F.col(l.j) -= pull / s.measure(l.j);
  }
}

template <int D>
void add_bend_force(const Structure<D>& s, Points<D>& F) {
  for (std::size_t b = 0; b < s.bends.size(); ++b) {
    const Bend& n = s.bends[b];
    // dE/dX_i = dE/dX_k = c D, dE/dX_j = -2 c D, with D the second-difference excess.
    const Eigen::Matrix<double, D, 1> g =
        n.stiffness * (s.position.col(n.i) - 2.0 * s.position.col(n.j) + s.position.col(n.k) -
                       s.bend_rest.col(static_cast<Eigen::Index>(b)));
    F.col(n.i) -= g / s.measure(n.i);
    F.col(n.j) += 2.0 * g / s.measure(n.j);
    F.col(n.k) -= g / s.measure(n.k);
  }
}

template <int D>
void compute_forces(const Structure<D>& s, Points<D>& F) {
  F.setZero(D, s.size());
  add_tether_force(s, F);
  add_stretch_force(s, F);
  if (!s.bends.empty()) add_bend_force(s, F);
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
