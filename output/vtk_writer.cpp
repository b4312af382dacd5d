#include "output/vtk_writer.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkPNGWriter.h>
#include <vtkUnsignedCharArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyLine.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataWriter.h>

#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <stdexcept>

namespace vpump {

namespace {
void attach(vtkPointData* pd, const std::vector<NodeArray>& arrays, vtkIdType n) {
  for (const auto& a : arrays) {
    if (static_cast<vtkIdType>(a.values.size()) != n * a.components)
      throw std::logic_error("VTK array " + a.name + " has the wrong size");
    vtkNew<vtkDoubleArray> arr;
    arr->SetName(a.name.c_str());
    arr->SetNumberOfComponents(a.components);
    arr->SetNumberOfTuples(n);
    std::copy(a.values.begin(), a.values.end(), arr->GetPointer(0));
    pd->AddArray(arr);
  }
}

template <class Writer>
void write_atomically(Writer& writer, const std::string& path) {
  const std::string tmp = path + ".tmp";
  writer->SetFileName(tmp.c_str());
  writer->SetDataModeToAppended();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1) throw std::runtime_error("cannot write " + path);
  std::filesystem::rename(tmp, path);
}
}  // namespace

void write_vti(const std::string& path, std::array<int, 3> dims, double h, const std::vector<NodeArray>& arrays) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetSpacing(h, h, h);
  image->SetOrigin(0.0, 0.0, 0.0);
  attach(image->GetPointData(), arrays, image->GetNumberOfPoints());
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetInputData(image);
  write_atomically(writer, path);
}

void write_vtp(const std::string& path, const std::vector<double>& points, const std::vector<std::vector<int>>& lines,
               const std::vector<NodeArray>& arrays) {
  const vtkIdType n = static_cast<vtkIdType>(points.size() / 3);
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(n);
  for (vtkIdType k = 0; k < n; ++k) pts->SetPoint(k, points[3 * k], points[3 * k + 1], points[3 * k + 2]);
  vtkNew<vtkCellArray> cells;
  for (const auto& line : lines) {
    cells->InsertNextCell(static_cast<vtkIdType>(line.size()));
    for (int id : line) cells->InsertCellPoint(id);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetLines(cells);
  attach(poly->GetPointData(), arrays, n);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  write_atomically(writer, path);
}

void write_vtp_quads(const std::string& path, const std::vector<double>& points,
                     const std::vector<std::array<int, 4>>& quads, const std::vector<NodeArray>& arrays) {
  const vtkIdType n = static_cast<vtkIdType>(points.size() / 3);
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(n);
  for (vtkIdType k = 0; k < n; ++k) pts->SetPoint(k, points[3 * k], points[3 * k + 1], points[3 * k + 2]);
  vtkNew<vtkCellArray> cells;
  for (const auto& q : quads) {
    const vtkIdType ids[4] = {q[0], q[1], q[2], q[3]};
    cells->InsertNextCell(4, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetPolys(cells);
  attach(poly->GetPointData(), arrays, n);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetInputData(poly);
  write_atomically(writer, path);
}

void write_png(const std::string& path, int nx, int ny, const std::vector<double>& values, double lo, double hi,
               int scale, const std::vector<std::array<double, 2>>& outline) {
  if (static_cast<std::size_t>(nx) * ny != values.size() || scale < 1) throw std::logic_error("write_png: bad image size");
  vtkNew<vtkLookupTable> lut;
  lut->SetTableRange(lo, hi > lo ? hi : lo + 1.0);
  lut->SetHueRange(0.667, 0.0);  // blue (low) to red (high)
  lut->SetSaturationRange(1.0, 1.0);
  lut->SetValueRange(0.35, 1.0);
  lut->Build();
  const int w = nx * scale, h = ny * scale;
  vtkNew<vtkImageData> image;
  image->SetDimensions(w, h, 1);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* px = static_cast<unsigned char*>(image->GetScalarPointer());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double rgb[3];
      lut->GetColor(values[static_cast<std::size_t>(y / scale) * nx + x / scale], rgb);
      for (int c = 0; c < 3; ++c) px[3 * (static_cast<std::size_t>(y) * w + x) + c] = static_cast<unsigned char>(255.0 * rgb[c] + 0.5);
    }
  for (const auto& o : outline) {
    const int x = static_cast<int>(o[0] * scale), y = static_cast<int>(o[1] * scale);
    if (x < 0 || x >= w || y < 0 || y >= h) continue;
    for (int c = 0; c < 3; ++c) px[3 * (static_cast<std::size_t>(y) * w + x) + c] = 255;
  }
  const std::string tmp = path + ".tmp";
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(image);
  writer->Write();
  if (writer->GetErrorCode() != 0) throw std::runtime_error("cannot write " + path);
  std::filesystem::rename(tmp, path);
}

void PvdCollection::add(double time, const std::string& file, int part) {
  entries_.push_back({time, part, file});
  const std::string tmp = path_ + ".tmp";
  {
    std::ofstream out(tmp);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "  <Collection>\n";
    for (const auto& e : entries_)
      out << fmt::format("    <DataSet timestep=\"{:.9g}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", e.time, e.part, e.file);
    out << "  </Collection>\n</VTKFile>\n";
    if (!out) throw std::runtime_error("cannot write " + path_);
  }
  std::filesystem::rename(tmp, path_);
}

}  // namespace vpump
