#pragma once
// VTK XML output through VTK's own writers: .vti image data for the fields,
// .vtp poly data for the markers, and a .pvd collection that ParaView opens
// as one time series.
#include <array>
#include <string>
#include <vector>

namespace vpump {

/// Values per node (or per marker), interleaved by component; nodes x-fastest.
struct NodeArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

/// Writes a .vti on the grid of `dims` nodes at spacing h from the origin.
void write_vti(const std::string& path, std::array<int, 3> dims, double h, const std::vector<NodeArray>& arrays);

/// Writes a .vtp of points (3 x N, interleaved) with polylines joining them.
void write_vtp(const std::string& path, const std::vector<double>& points, const std::vector<std::vector<int>>& lines,
               const std::vector<NodeArray>& arrays);

/// Writes a .vtp of points with quadrilateral cells: a surface mesh.
void write_vtp_quads(const std::string& path, const std::vector<double>& points,
                     const std::vector<std::array<int, 4>>& quads, const std::vector<NodeArray>& arrays);

/// Writes a PNG of a scalar image of nx x ny values (x fastest, row 0 at the
/// bottom), colour-mapped over [lo, hi] by a VTK lookup table (dark blue to
/// red), each value drawn as scale x scale pixels, with the `outline` points
/// (in image coordinates, cells) drawn white on top. No display is needed.
void write_png(const std::string& path, int nx, int ny, const std::vector<double>& values, double lo, double hi,
               int scale, const std::vector<std::array<double, 2>>& outline);

/// A .pvd collection, rewritten whole at every add so it is valid at any moment.
class PvdCollection {
 public:
  explicit PvdCollection(std::string path) : path_(std::move(path)) {}
  /// `file` is relative to the .pvd's folder.
  void add(double time, const std::string& file, int part = 0);

 private:
  struct Entry {
    double time;
    int part;
    std::string file;
  };
  std::string path_;
  std::vector<Entry> entries_;
};

}  // namespace vpump
