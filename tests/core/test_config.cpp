// INI parsing against the schema: typed values, overrides, and the errors of docs/guide.md.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/schema.hpp"
#include "core/config.hpp"
#include "core/error.hpp"

using namespace vpump;

namespace {
std::string write_ini(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("vpump_test_" + name + ".ini");
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, ReadsTypedValuesAndDefaults) {
  const auto path = write_ini("typed", "[pump]\nfrequency = 2.15 ; a comment\n[domain]\ncells = 256 64\n");
  const Config c = Config::load(path, {}, vpump_schema());
  EXPECT_DOUBLE_EQ(c.real("pump.frequency"), 2.15);
  EXPECT_EQ(c.integers("domain.cells"), (std::vector<long>{256, 64}));
  EXPECT_DOUBLE_EQ(c.real("pump.duty"), 0.5);  // default
  EXPECT_EQ(c.origin("pump.frequency"), path + ":2");
  EXPECT_EQ(c.origin("pump.duty"), "default");
}

TEST(Config, OverridesReplaceFileValues) {
  const auto path = write_ini("override", "[pump]\nfrequency = 2.15\n");
  const Config c = Config::load(path, {"pump.frequency=10", "ib.kernel = roma3"}, vpump_schema());
  EXPECT_DOUBLE_EQ(c.real("pump.frequency"), 10.0);
  EXPECT_EQ(c.text("ib.kernel"), "roma3");
  EXPECT_EQ(c.origin("pump.frequency"), "--set");
}

TEST(Config, UnknownSectionAndKeyNameThemAndTheAccepted) {
  const auto a = write_ini("badsec", "[pumps]\nfrequency = 1\n");
  const auto msg_a = error_of([&] { Config::load(a, {}, vpump_schema()); });
  EXPECT_NE(msg_a.find("unknown section [pumps]"), std::string::npos) << msg_a;
  EXPECT_NE(msg_a.find(":2"), std::string::npos) << msg_a;  // reported at its first key
  const auto b = write_ini("badkey", "[pump]\n\nfreq = 1\n");
  const auto msg_b = error_of([&] { Config::load(b, {}, vpump_schema()); });
  EXPECT_NE(msg_b.find(":3: unknown key 'freq' in [pump]"), std::string::npos) << msg_b;
  EXPECT_NE(msg_b.find("frequency"), std::string::npos) << msg_b;
  const auto msg_c = error_of([&] { Config::load(b, {"pump.nope=1"}, vpump_schema()); });
  EXPECT_FALSE(msg_c.empty());
  const auto good = write_ini("good", "[pump]\nfrequency = 1\n");
  const auto msg_d = error_of([&] { Config::load(good, {"pump.nope=1"}, vpump_schema()); });
  EXPECT_NE(msg_d.find("--set pump.nope=1: unknown key 'nope'"), std::string::npos) << msg_d;
  EXPECT_NE(error_of([&] { Config::load(good, {"frequency"}, vpump_schema()); }).find("SECTION.KEY=VALUE"),
            std::string::npos);
}

TEST(Config, MalformedNumbersAndNaNAreRejected) {
  for (const char* bad : {"abc", "1.0x", "nan", "inf", "1 2", ""}) {
    const Config c = Config::from_overrides({std::string("pump.frequency=") + bad}, vpump_schema());
    const auto msg = error_of([&] { (void)c.real("pump.frequency"); });
    EXPECT_NE(msg.find("pump.frequency"), std::string::npos) << bad << ": " << msg;
  }
  const Config c = Config::from_overrides({"domain.cells=512 x"}, vpump_schema());
  EXPECT_NE(error_of([&] { (void)c.integers("domain.cells"); }).find("domain.cells"), std::string::npos);
}

TEST(Config, MissingFileAndDuplicatesAreInputErrors) {
  EXPECT_NE(error_of([] { Config::load("/nonexistent/x.ini", {}, vpump_schema()); }).find("/nonexistent/x.ini"),
            std::string::npos);
  const auto dup = write_ini("dup", "[pump]\nfrequency = 1\nfrequency = 2\n");
  EXPECT_NE(error_of([&] { Config::load(dup, {}, vpump_schema()); }).find("given twice"), std::string::npos);
}

TEST(Config, ALineLongerThanTheParsersBufferIsRefusedWithItsLine) {
  // A long line would otherwise come back in pieces, the rest read as a line of its own.
  const auto path = write_ini("long", "[pump]\n; " + std::string(300, 'x') + " frequency = 2\nfrequency = 3\n");
  const std::string e = error_of([&] { Config::load(path, {}, vpump_schema()); });
  EXPECT_NE(e.find(path + ":2: line longer than"), std::string::npos) << e;
}

TEST(Config, ResolvedIniListsEveryKeyAndReadsBack) {
  Config c = Config::from_overrides({"pump.frequency=3"}, vpump_schema());
  c.resolve("time.dt", "0.0001");
  const auto path = write_ini("resolved", c.resolved_ini());
  const Config back = Config::load(path, {}, vpump_schema());
  for (const auto& k : vpump_schema().keys()) EXPECT_EQ(back.text(k.key), c.text(k.key)) << k.key;
  EXPECT_DOUBLE_EQ(back.real("time.dt"), 1e-4);
  // every line fits the parser's buffer, however long a key's description
  std::istringstream lines(c.resolved_ini());
  for (std::string line; std::getline(lines, line);) EXPECT_LT(line.size(), 150u) << line;
}
