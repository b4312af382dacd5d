#pragma once
// Runs the built vpump_lbm in a scratch folder and captures its exit status and stderr.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace vpump::test {

struct Outcome {
  int status = -1;
  std::string err;
};

inline Outcome run_command(const std::string& args, const std::string& exe = VPUMP_LBM_EXE) {
  const std::string cmd = exe + " " + args + " --quiet 2>&1 1>/dev/null";
  Outcome o;
  FILE* pipe = popen(cmd.c_str(), "r");
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), pipe)) o.err += buf.data();
  const int raw = pclose(pipe);
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return o;
}

inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / "vpump_app_tests" / name;
  std::filesystem::remove_all(d);
  return d;
}

inline std::string shipped(const std::string& ini) { return std::string(VPUMP_SOURCE_DIR) + "/apps/" + ini; }

}  // namespace vpump::test
