// A short tank2d run end to end: the run folder, its files and their contents.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/app_test_util.hpp"
#include "output/series.hpp"

#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPNGReader.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>

using namespace vpump::test;

TEST(LbmRun, ShortTank2DRunWritesAConsistentRunFolder) {
  const auto out = scratch_dir("short_run");
  const auto o = run_command(shipped("tank2d.ini") +
                             " --set 'domain.cells=256 64' --set time.t_end=0.2 --set pump.frequency=5"
                             " --set output.field_interval=0.1 --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.err;
  std::ifstream in(out / "summary.json");
  const auto s = nlohmann::json::parse(in);
  for (const char* key : {"solver", "model", "steps", "dt", "t_end", "net_flow", "net_flow_last_periods", "periods_used",
                          "wall_seconds", "max_mach", "mass_drift_rel"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["solver"], "lbm");
  EXPECT_EQ(s["model"], "tank2d");
  EXPECT_NEAR(s["t_end"].get<double>(), 0.2, s["dt"].get<double>());
  EXPECT_LT(s["mass_drift_rel"].get<double>(), 1e-10);
  EXPECT_LT(s["max_mach"].get<double>(), 0.1);
  EXPECT_GT(s["max_mach"].get<double>(), 1e-4);  // the pump did move the fluid
  EXPECT_EQ(s["periods_used"].get<int>(), 1);
  // One whole period cannot show a steady state (at least 5 are needed), and the summary says so.
  EXPECT_EQ(s["steady_state"]["reached"], false);
  EXPECT_GT(s["steady_state"]["rms_flux"].get<double>(), 0.0);
  EXPECT_EQ(s["net_flow_last_periods_uncertainty"].get<double>(), 0.0);
  // The loops over that period at the 500 sections and the paper's five named ones.
  const auto& loops = s["loops"];
  EXPECT_EQ(loops["sections"], 500);
  EXPECT_EQ(loops["periods"], 1);
  EXPECT_EQ(loops["named"].size(), 5u);
  EXPECT_EQ(loops["space_average"]["open_sections"], 500);
  const auto area = vpump::read_series((out / "series.h5").string(), "/loops/signed_area");
  const auto pp = vpump::read_series((out / "series.h5").string(), "/loops/pressure_power");
  const auto ep = vpump::read_series((out / "series.h5").string(), "/loops/elastic_power");
  ASSERT_EQ(area.size(), 500u);
  // Eq. 21: pressure power + elastic power = signed area (exactly, in the discrete split).
  double worst = 0.0, scale = 0.0, mean = 0.0;
  for (std::size_t k = 0; k < area.size(); ++k) {
    worst = std::max(worst, std::abs(pp[k] + ep[k] - area[k]));
    scale = std::max(scale, std::abs(area[k]));
    mean += area[k] / area.size();
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-9 * scale);
  EXPECT_NEAR(loops["space_average"]["signed_area"].get<double>(), mean, 1e-9 * scale);
  const auto named_q = vpump::read_series((out / "series.h5").string(), "/sections/x");
  EXPECT_EQ(named_q.size(), 5u);

  const auto t = vpump::read_series((out / "series.h5").string(), "/time");
  const auto q = vpump::read_series((out / "series.h5").string(), "/flux");
  const auto p = vpump::read_series((out / "series.h5").string(), "/pressure");
  ASSERT_EQ(t.size(), q.size());
  ASSERT_EQ(t.size(), p.size());
  EXPECT_GE(t.size(), 200u);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_GT(t[i], t[i - 1]);
  EXPECT_TRUE(std::filesystem::exists(out / "config.resolved.ini"));
  EXPECT_TRUE(std::filesystem::exists(out / "fields/tank2d.pvd"));
  EXPECT_TRUE(std::filesystem::exists(out / "fields/fluid_000002.vti"));
  EXPECT_TRUE(std::filesystem::exists(out / "fields/markers_000002.vtp"));

  // The fields read back with VTK's readers and hold the named arrays.
  auto reader = vtkSmartPointer<vtkXMLImageDataReader>::New();
  reader->SetFileName((out / "fields/fluid_000002.vti").c_str());
  reader->Update();
  vtkImageData* img = reader->GetOutput();
  EXPECT_EQ(img->GetNumberOfPoints(), 256 * 64);
  for (const char* name : {"velocity", "pressure", "vorticity"})
    EXPECT_NE(img->GetPointData()->GetArray(name), nullptr) << name;
  auto markers = vtkSmartPointer<vtkXMLPolyDataReader>::New();
  markers->SetFileName((out / "fields/markers_000002.vtp").c_str());
  markers->Update();
  EXPECT_EQ(markers->GetOutput()->GetNumberOfPoints(), 2 * 342 + 2352);
  EXPECT_EQ(markers->GetOutput()->GetNumberOfLines(), 3);

  // config.resolved.ini reproduces the run's configuration.
  const auto again = scratch_dir("short_run_again");
  const auto o2 = run_command((out / "config.resolved.ini").string() + " --out " + again.string());
  ASSERT_EQ(o2.status, 0) << o2.err;
  std::ifstream in2(again / "summary.json");
  const auto s2 = nlohmann::json::parse(in2);
  EXPECT_EQ(s2["net_flow"], s["net_flow"]);
  EXPECT_EQ(s2["steps"], s["steps"]);
}

TEST(LbmRun, OneAndTwoThreadsGiveTheSameBits) {
  // Spreading runs markers in a fixed order and every reduction has a fixed
  // order, so the whole coupled run is independent of the thread count.
  std::vector<double> flux[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const auto out = scratch_dir("threads_" + std::to_string(threads));
    const auto o = run_command(shipped("tank2d.ini") +
                               " --set 'domain.cells=256 64' --set time.t_end=0.1 --set pump.frequency=5"
                               " --set output.field_interval=0 --threads " + std::to_string(threads) +
                               " --out " + out.string());
    ASSERT_EQ(o.status, 0) << o.err;
    flux[threads - 1] = vpump::read_series((out / "series.h5").string(), "/flux");
  }
  ASSERT_GT(flux[0].size(), 50u);
  EXPECT_EQ(flux[0], flux[1]);
}

TEST(LbmRun, OneAndTwoThreadsGiveTheSameBitsOnTheLoop) {
  std::vector<double> flux[2], volume[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const auto out = scratch_dir("loop_threads_" + std::to_string(threads));
    const auto o = run_command(shipped("loop3d.ini") +
                               " --set 'domain.cells=16 64 32' --set time.t_end=0.02 --set output.field_interval=0"
                               " --threads " + std::to_string(threads) + " --out " + out.string());
    ASSERT_EQ(o.status, 0) << o.err;
    flux[threads - 1] = vpump::read_series((out / "series.h5").string(), "/flux");
    volume[threads - 1] = vpump::read_series((out / "series.h5").string(), "/volume");
  }
  ASSERT_GT(flux[0].size(), 15u);
  EXPECT_EQ(flux[0], flux[1]);
  EXPECT_EQ(volume[0], volume[1]);
}

TEST(SpectralRun, OneAndTwoThreadsGiveTheSameBitsInBothModels) {
  // FFTW_ESTIMATE plans, one field per thread, and the section loops in fixed
  // order: the spectral run does not depend on the thread count either.
  const std::pair<std::string, std::string> cases[] = {
      {"tank2d.ini", " --set 'domain.cells=256 64' --set time.t_end=0.05 --set pump.frequency=5"},
      {"loop3d.ini", " --set 'domain.cells=16 64 32' --set time.t_end=0.02"}};
  for (const auto& [ini, args] : cases) {
    std::vector<double> flux[2], pressure[2];
    for (int threads = 1; threads <= 2; ++threads) {
      const auto out = scratch_dir("spectral_threads_" + std::to_string(threads));
      const auto o = run_command(shipped(ini) + args + " --set output.field_interval=0 --threads " +
                                     std::to_string(threads) + " --out " + out.string(),
                                 VPUMP_SPECTRAL_EXE);
      ASSERT_EQ(o.status, 0) << o.err;
      flux[threads - 1] = vpump::read_series((out / "series.h5").string(), "/flux");
      pressure[threads - 1] = vpump::read_series((out / "series.h5").string(), "/pressure");
    }
    ASSERT_GT(flux[0].size(), 15u) << ini;
    EXPECT_EQ(flux[0], flux[1]) << ini;
    EXPECT_EQ(pressure[0], pressure[1]) << ini;
  }
}

TEST(LoopRun, ShortLoop3DRunsWithBothSolversAndWritesReadableVortexFields) {
  // A coarse loop (h = 0.25), a few steps of the shipped loop3d.ini with each solver.
  for (const std::string exe : {VPUMP_LBM_EXE, VPUMP_SPECTRAL_EXE}) {
    const auto out = scratch_dir("loop3d_" + std::filesystem::path(exe).filename().string());
    const auto o = run_command(shipped("loop3d.ini") +
                                   " --set 'domain.cells=16 64 32' --set time.t_end=0.04 --set output.field_interval=0.02"
                                   " --out " + out.string(),
                               exe);
    ASSERT_EQ(o.status, 0) << o.err;
    std::ifstream in(out / "summary.json");
    const auto s = nlohmann::json::parse(in);
    EXPECT_EQ(s["model"], "loop3d");
    for (const char* key : {"volume_drift_rel", "volume0", "net_flow", "periods_used"}) EXPECT_TRUE(s.contains(key)) << key;
    // The undeformed coarse mesh (44 x 270 points) encloses pi R^2 (16 + 4 pi) less its inscribed deficit.
    EXPECT_NEAR(s["volume0"].get<double>(), 57.436, 0.25);
    EXPECT_LT(s["volume_drift_rel"].get<double>(), 1e-3);
    const auto v = vpump::read_series((out / "series.h5").string(), "/volume");
    const auto q = vpump::read_series((out / "series.h5").string(), "/flux");
    ASSERT_EQ(v.size(), q.size());
    EXPECT_GE(v.size(), 30u);  // one sample per step where dt exceeds the 1 ms sample interval
    EXPECT_NEAR(v.front(), s["volume0"].get<double>(), 1e-12);

    auto reader = vtkSmartPointer<vtkXMLImageDataReader>::New();
    reader->SetFileName((out / "fields/fluid_000002.vti").c_str());
    reader->Update();
    vtkImageData* img = reader->GetOutput();
    EXPECT_EQ(img->GetNumberOfPoints(), 16 * 64 * 32);
    for (const char* name : {"velocity", "pressure", "vorticity", "vorticity_magnitude", "q_criterion", "lambda2"})
      ASSERT_NE(img->GetPointData()->GetArray(name), nullptr) << name;
    EXPECT_EQ(img->GetPointData()->GetArray("vorticity")->GetNumberOfComponents(), 3);
    EXPECT_GT(img->GetPointData()->GetArray("vorticity_magnitude")->GetRange()[1], 0.0);  // the pump stirred the fluid
    auto markers = vtkSmartPointer<vtkXMLPolyDataReader>::New();
    markers->SetFileName((out / "fields/markers_000002.vtp").c_str());
    markers->Update();
    EXPECT_EQ(markers->GetOutput()->GetNumberOfPoints(), s["markers"].get<int>());
    EXPECT_EQ(markers->GetOutput()->GetNumberOfPolys(), s["markers"].get<int>());  // one quad per point
    // The mid-plane picture decodes as a 4x upscaled RGB image of the y-z plane.
    auto png = vtkSmartPointer<vtkPNGReader>::New();
    png->SetFileName((out / "fields/vorticity_000002.png").c_str());
    png->Update();
    int dims[3];
    png->GetOutput()->GetDimensions(dims);
    EXPECT_EQ(dims[0], 4 * 64);
    EXPECT_EQ(dims[1], 4 * 32);
    EXPECT_EQ(png->GetOutput()->GetNumberOfScalarComponents(), 3);
    EXPECT_TRUE(std::filesystem::exists(out / "fields/loop3d.pvd"));
  }
}

TEST(LoopRun, LeftAndRightThirdsGiveMirrorImageFlows) {
  // y -> Ly - y maps the loop, the grid and both fluids' discretisations onto
  // themselves, the left third onto the right third, and the flux through the
  // top tube onto its negative. So Q_right(t) = -Q_left(t), up to rounding, and
  // the middle third (its own mirror image) gives Q = 0.
  for (const std::string exe : {VPUMP_LBM_EXE, VPUMP_SPECTRAL_EXE}) {
    std::vector<double> q[3];
    const char* sections[3][2] = {{"0", "0.3333333333333333"}, {"0.6666666666666667", "1"},
                                  {"0.3333333333333333", "0.6666666666666667"}};
    for (int m = 0; m < 3; ++m) {
      const auto out = scratch_dir("loop3d_third_" + std::to_string(m));
      const auto o = run_command(shipped("loop3d.ini") +
                                     " --set 'domain.cells=16 64 32' --set time.t_end=0.06 --set output.field_interval=0"
                                     " --set pump.start=" + sections[m][0] + " --set pump.end=" + sections[m][1] +
                                     " --out " + out.string(),
                                 exe);
      ASSERT_EQ(o.status, 0) << o.err;
      q[m] = vpump::read_series((out / "series.h5").string(), "/flux");
    }
    ASSERT_EQ(q[0].size(), q[1].size());
    double scale = 0.0, asym = 0.0, middle = 0.0;
    for (std::size_t i = 0; i < q[0].size(); ++i) {
      scale = std::max(scale, std::abs(q[0][i]));
      asym = std::max(asym, std::abs(q[0][i] + q[1][i]));
      middle = std::max(middle, std::abs(q[2][i]));
    }
    std::printf("%s: max |Q_left| %.3e, max |Q_left + Q_right| %.3e, max |Q_middle| %.3e\n", exe.c_str(), scale, asym,
                middle);
    EXPECT_GT(scale, 1e-3);  // the pump moves fluid through the top tube
    EXPECT_LT(asym, 1e-8 * scale);
    EXPECT_LT(middle, 1e-8 * scale);
  }
}

TEST(LbmRun, AnEarlierRunIsRefusedWithoutForceAndReplacedWithIt) {
  const auto out = scratch_dir("reuse");
  const std::string args = shipped("tank2d.ini") +
                           " --set 'domain.cells=128 32' --set time.t_end=0.01 --set output.field_interval=0.005"
                           " --quiet --out " + out.string();
  ASSERT_EQ(run_command(args).status, 0);
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string first = read(out / "summary.json");
  // A second run into the same folder: exit 2, a message naming the folder and --force, nothing touched.
  const auto again = run_command(args + " --set pump.frequency=3");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.err.find(out.string()), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(read(out / "summary.json"), first);
  // With --force the earlier run's files go first: the new summary, and no stale field dumps.
  std::ofstream(out / "fields" / "stale_from_earlier_run.vti") << "x";
  const auto forced = run_command(args + " --set pump.frequency=3 --force");
  ASSERT_EQ(forced.status, 0) << forced.err;
  const auto s = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(s["frequency"], 3.0);
  EXPECT_FALSE(std::filesystem::exists(out / "fields" / "stale_from_earlier_run.vti"));
  EXPECT_TRUE(std::filesystem::exists(out / "fields" / "tank2d.pvd"));
}
