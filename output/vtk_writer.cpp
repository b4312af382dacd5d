#include "output/vtk_writer.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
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
