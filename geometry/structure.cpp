#include "geometry/structure.hpp"

#include <algorithm>
#include <stdexcept>

namespace vpump {

template <int D>
const PointGroup& Structure<D>::group(const std::string& name) const {
  for (const auto& g : groups)
    if (g.name == name) return g;
  throw std::logic_error("vpump: no point group named " + name);
}

template <int D>
const PointGroup& Structure<D>::add_fiber(const std::string& name, const Points<D>& points, double point_measure,
                                          double stretch, double tether_stiffness, bool closed) {
  const int first = size();
  const int n = static_cast<int>(points.cols());
  position.conservativeResize(D, first + n);
  target.conservativeResize(D, first + n);
  tether.conservativeResize(first + n);
  measure.conservativeResize(first + n);
  position.middleCols(first, n) = points;
  target.middleCols(first, n) = points;
  tether.segment(first, n).setConstant(tether_stiffness);
  measure.segment(first, n).setConstant(point_measure);
  const int nlinks = closed ? n : n - 1;
  for (int k = 0; k < nlinks; ++k) {
    const int i = first + k;
    const int j = first + (k + 1) % n;
    links.push_back({i, j, (position.col(j) - position.col(i)).norm(), stretch});
  }
  groups.push_back({name, first, n, closed});
  return groups.back();
}

template <int D>
void Structure<D>::add_bend(int i, int j, int k, double c_b) {
  const double ds = 0.5 * ((position.col(j) - position.col(i)).norm() + (position.col(k) - position.col(j)).norm());
  bends.push_back({i, j, k, c_b / (ds * ds * ds)});
  // Geometric growth: resizing by one column per bend copies the whole matrix
  // every time (quadratic; minutes for loop3d's 90k bends where realloc cannot
  // grow in place, e.g. under the address sanitizer). shrink_bends() trims it.
  const auto n = static_cast<Eigen::Index>(bends.size());
  if (bend_rest.cols() < n) bend_rest.conservativeResize(D, std::max<Eigen::Index>(2 * bend_rest.cols(), 64));
  bend_rest.col(n - 1) = position.col(i) - 2.0 * position.col(j) + position.col(k);
}

template <int D>
void Structure<D>::shrink_bends() {
  bend_rest.conservativeResize(D, static_cast<Eigen::Index>(bends.size()));
}

template struct Structure<2>;
template struct Structure<3>;

}  // namespace vpump
