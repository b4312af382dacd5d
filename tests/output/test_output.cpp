// Output files read back with HDF5's and VTK's own readers.
#include <gtest/gtest.h>

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "output/series.hpp"
#include "output/summary.hpp"
#include "output/vtk_writer.hpp"

using namespace vpump;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "vpump_test_output";
  fs::create_directories(dir);
  return dir / name;
}
}  // namespace

TEST(Series, AppendsAcrossFlushesAndReadsBack) {
  const auto path = scratch("series.h5").string();
  {
    SeriesFile s(path, {"time", "flux"}, {"s", "cm^2/s"});
    for (int i = 0; i < 5000; ++i) {
      s.append({0.001 * i, std::sin(0.01 * i)});
      if (i == 1234) s.flush();
    }
    s.attribute("dt", 0.001);
  }
  const auto t = read_series(path, "/time");
  const auto q = read_series(path, "/flux");
  ASSERT_EQ(t.size(), 5000u);
  ASSERT_EQ(q.size(), 5000u);
  EXPECT_DOUBLE_EQ(t[4321], 4.321);
  EXPECT_DOUBLE_EQ(q[4999], std::sin(49.99));
  EXPECT_THROW(read_series(path, "/missing"), InputError);
  EXPECT_THROW(read_series(scratch("nothing.h5").string(), "/time"), InputError);
}

TEST(Vtk, ImageDataAndMarkersReadBackWithNamedArrays) {
  const std::array<int, 3> dims{6, 4, 1};
  NodeArray vel{"velocity", 3, {}}, p{"pressure", 1, {}};
  for (int n = 0; n < 24; ++n) {
    vel.values.insert(vel.values.end(), {1.0 * n, -1.0 * n, 0.0});
    p.values.push_back(0.5 * n);
  }
  const auto vti = scratch("f.vti").string();
  write_vti(vti, dims, 0.25, {vel, p});
  auto reader = vtkSmartPointer<vtkXMLImageDataReader>::New();
  reader->SetFileName(vti.c_str());
  reader->Update();
  vtkImageData* img = reader->GetOutput();
  int d[3];
  img->GetDimensions(d);
  EXPECT_EQ(d[0], 6);
  EXPECT_EQ(d[1], 4);
  EXPECT_DOUBLE_EQ(img->GetSpacing()[0], 0.25);
  vtkDataArray* v = img->GetPointData()->GetArray("velocity");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->GetNumberOfComponents(), 3);
  EXPECT_DOUBLE_EQ(v->GetComponent(7, 1), -7.0);
  ASSERT_NE(img->GetPointData()->GetArray("pressure"), nullptr);
  EXPECT_DOUBLE_EQ(img->GetPointData()->GetArray("pressure")->GetComponent(23, 0), 11.5);

  const auto vtp = scratch("m.vtp").string();
  write_vtp(vtp, {0, 0, 0, 1, 0, 0, 1, 1, 0}, {{0, 1, 2, 0}}, {{"tension", 1, {1.0, 2.0, 3.0}}});
  auto preader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
  preader->SetFileName(vtp.c_str());
  preader->Update();
  vtkPolyData* poly = preader->GetOutput();
  EXPECT_EQ(poly->GetNumberOfPoints(), 3);
  EXPECT_EQ(poly->GetNumberOfLines(), 1);
  ASSERT_NE(poly->GetPointData()->GetArray("tension"), nullptr);
  EXPECT_DOUBLE_EQ(poly->GetPointData()->GetArray("tension")->GetComponent(2, 0), 3.0);

  PvdCollection pvd(scratch("c.pvd").string());
  pvd.add(0.0, "f.vti");
  pvd.add(0.5, "m.vtp", 1);
  std::ifstream in(scratch("c.pvd"));
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("timestep=\"0.5\" group=\"\" part=\"1\" file=\"m.vtp\""), std::string::npos);
  EXPECT_FALSE(fs::exists(scratch("c.pvd.tmp")));
}

TEST(Summary, JsonIsWrittenAtomically) {
  const auto path = scratch("summary.json").string();
  write_json(path, {{"net_flow", 1.5}});
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(j["net_flow"].get<double>(), 1.5);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}
