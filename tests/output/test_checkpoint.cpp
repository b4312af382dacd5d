// Checkpoint files and resumable series: round trips, atomic replacement, and
// refusal of damaged files (the end-to-end restart test is tests/apps/test_restart.py).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "output/checkpoint.hpp"
#include "output/series.hpp"

using namespace vpump;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "vpump_test_checkpoint";
  fs::create_directories(dir);
  fs::remove(dir / name);
  fs::remove(dir / (name + ".tmp"));
  return dir / name;
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

TEST(Checkpoint, RoundTripIsBitwiseIncludingSpecialValues) {
  const auto path = scratch("round_trip.h5");
  const std::vector<double> values{0.0, -0.0, 1.0 / 3.0, 1e-310, std::numeric_limits<double>::infinity(),
                                   std::numeric_limits<double>::quiet_NaN(), -7.25e300};
  {
    CheckpointWriter w(path.string());
    w.text("solver", "lbm");
    w.integer("step", 123456789012LL);
    w.real("time", 0.1 + 0.2);
    w.array("fluid/populations", values);
    w.array("run/empty", std::vector<double>{});
    w.commit();
  }
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  const CheckpointReader r(path.string());
  EXPECT_EQ(r.text("solver"), "lbm");
  EXPECT_EQ(r.integer("step"), 123456789012LL);
  EXPECT_TRUE(same_bits(r.real("time"), 0.1 + 0.2));
  const auto back = r.array("fluid/populations");
  ASSERT_EQ(back.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) EXPECT_TRUE(same_bits(back[i], values[i])) << i;
  EXPECT_TRUE(r.array("run/empty").empty());
  EXPECT_NO_THROW(r.verify());
  std::vector<double> wrong(values.size() + 1);
  EXPECT_THROW(r.array_into("fluid/populations", wrong.data(), wrong.size()), InputError);
  EXPECT_THROW((void)r.real("absent"), InputError);
  EXPECT_THROW((void)r.array("absent"), InputError);
}

TEST(Checkpoint, AnUncommittedCheckpointLeavesThePreviousOneInPlace) {
  const auto path = scratch("atomic.h5");
  {
    CheckpointWriter w(path.string());
    w.integer("step", 1);
    w.commit();
  }
  {
    CheckpointWriter w(path.string());  // abandoned (e.g. an exception while writing)
    w.integer("step", 2);
    EXPECT_TRUE(fs::exists(path.string() + ".tmp"));
  }
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  EXPECT_EQ(CheckpointReader(path.string()).integer("step"), 1);
}

TEST(Checkpoint, DamagedOrForeignFilesAreInputErrors) {
  const auto path = scratch("damaged.h5");
  const std::vector<double> big(20000, 0.5);
  {
    CheckpointWriter w(path.string());
    w.array("fluid/populations", big);
    w.commit();
  }
  // A flipped byte in the data: the hash catches it.
  const auto size = fs::file_size(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(size / 2));
    char c = 0;
    f.read(&c, 1);
    f.seekp(static_cast<std::streamoff>(size / 2));
    c = static_cast<char>(c ^ 0x10);
    f.write(&c, 1);
  }
  {
    const CheckpointReader r(path.string());
    EXPECT_THROW(r.verify(), InputError);
  }
  fs::resize_file(path, size / 3);
  EXPECT_THROW(CheckpointReader{path.string()}, InputError);
  { std::ofstream(path) << "plain text\n"; }
  EXPECT_THROW(CheckpointReader{path.string()}, InputError);
  EXPECT_THROW(CheckpointReader{(path.parent_path() / "missing.h5").string()}, InputError);
  // An HDF5 file that is not a checkpoint.
  fs::remove(path);
  { SeriesFile s(path.string(), {"time"}, {"s"}); }
  EXPECT_THROW(CheckpointReader{path.string()}, InputError);
}

TEST(Checkpoint, ASeriesResumesAtTheCheckpointsRowCount) {
  const auto path = scratch("series.h5");
  {
    SeriesFile s(path.string(), {"time", "flux"}, {"s", "cm^2/s"});
    MatrixSeries m(s, "/sections/flux", 2, "cm^2/s");
    for (int i = 0; i < 10; ++i) {
      s.append({0.1 * i, 1.0 * i});
      m.append({1.0 * i, -1.0 * i});
    }
    m.flush();
    s.flush();
  }
  // Rows 7..9 were written after the checkpoint (7 rows): they go, and the run appends from row 7.
  EXPECT_NO_THROW(check_resumable(path.string(), {"/time", "/flux", "/sections/flux"}, 7));
  EXPECT_THROW(check_resumable(path.string(), {"/time", "/flux"}, 11), InputError);
  EXPECT_THROW(check_resumable(path.string(), {"/time", "/pressure"}, 7), InputError);
  {
    SeriesFile s(path.string(), {"time", "flux"}, SeriesFile::Resume{7});
    MatrixSeries m(s, "/sections/flux", 2, SeriesFile::Resume{7});
    EXPECT_EQ(s.rows(), 7u);
    s.append({0.7, 70.0});
    m.append({70.0, -70.0});
    m.flush();
    s.flush();
  }
  const auto t = read_series(path.string(), "/time"), q = read_series(path.string(), "/flux");
  ASSERT_EQ(t.size(), 8u);
  EXPECT_EQ(q[6], 6.0);
  EXPECT_EQ(q[7], 70.0);
  EXPECT_THROW(SeriesFile(path.string(), {"time", "width"}, SeriesFile::Resume{7}), InputError);
}
