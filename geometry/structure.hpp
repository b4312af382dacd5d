#pragma once
// The Lagrangian structure both fluids consume (docs/model.md §1).
//
// Points carry a position X, a tether target Z with stiffness c_t, and a
// Lagrangian measure (ds in 2D, dr ds in 3D) used when spreading. Fibers are
// stored as links between point pairs, each with its rest length and
// stretching stiffness c_s. The initial configuration is the rest state.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace vpump {

template <int D>
using Points = Eigen::Matrix<double, D, Eigen::Dynamic>;

/// One link of a fiber: E = 1/2 c_s rest (|X_j - X_i| / rest - 1)^2.
struct Link {
  int i = 0;
  int j = 0;
  double rest = 0.0;
  double stiffness = 0.0;
};

/// One bending triplet of a fiber, i - j - k consecutive:
/// E = 1/2 stiffness |(X_i - 2 X_j + X_k) - rest|^2, with stiffness = c_b / ds^3
/// (the discrete 1/2 c_b Int |X_ss - X0_ss|^2 ds) and `rest` the initial second
/// difference, so a fiber in its initial shape (curved or not) feels no force.
struct Bend {
  int i = 0;
  int j = 0;
  int k = 0;
  double stiffness = 0.0;
};

/// A contiguous, named range of points, e.g. one tube wall.
struct PointGroup {
  std::string name;
  int first = 0;
  int count = 0;
  bool closed = false;  // a closed fiber (the last point links to the first)
};

template <int D>
struct Structure {
  Points<D> position;        // X, current
  Points<D> target;          // Z, tether targets (moved by the pump)
  Eigen::VectorXd tether;    // c_t per point
  Eigen::VectorXd measure;   // ds (2D) or dr ds (3D) per point
  std::vector<Link> links;   // stretching
  std::vector<Bend> bends;   // bending
  Points<D> bend_rest;       // one column per bend: the initial X_i - 2 X_j + X_k
  std::vector<PointGroup> groups;

  [[nodiscard]] int size() const { return static_cast<int>(position.cols()); }
  [[nodiscard]] const PointGroup& group(const std::string& name) const;

  /// Appends a fiber of `points` (columns) with uniform measure, stiffness and
  /// tether; links between consecutive points get their initial spacings as
  /// rest lengths. Returns the group.
  const PointGroup& add_fiber(const std::string& name, const Points<D>& points, double measure, double stretch,
                              double tether, bool closed);

  /// Adds a bend over consecutive points i, j, k of one fiber, with
  /// stiffness c_b / ds^3 where ds is the mean of the two rest spacings.
  void add_bend(int i, int j, int k, double c_b);
  /// After the last add_bend: bend_rest keeps exactly one column per bend.
  void shrink_bends();
};

extern template struct Structure<2>;
extern template struct Structure<3>;

}  // namespace vpump
