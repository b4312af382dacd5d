// libFuzzer target: the INI reader and the --set overrides (core/config.cpp)
// against the shipped key schema (apps/schema.cpp), under ASan and UBSan.
//
// An input is INI text, optionally followed by a NUL byte and override lines
// ("section.key=value", one per line). The target loads it as vpump_lbm would,
// then asks every key of the schema for every type. The property checked:
// nothing crashes, hangs or trips a sanitizer, and every rejection is an
// InputError (the exit-2 path of both solvers); any other exception escapes
// and libFuzzer reports it as a crash.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "apps/schema.hpp"
#include "core/config.hpp"
#include "core/error.hpp"

using namespace vpump;

namespace {
template <class F>
void accept_input_error(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = in.find('\0');
  const std::string ini = in.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::size_t start = nul + 1;
    while (start <= in.size()) {
      const std::size_t end = std::min(in.find('\n', start), in.size());
      overrides.push_back(in.substr(start, end - start));
      start = end + 1;
    }
  }
  static const std::string path = "/tmp/vpump_fuzz_config_" + std::to_string(getpid()) + ".ini";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(ini.data(), 1, ini.size(), f);
    std::fclose(f);
  } else {
    return 0;
  }
  accept_input_error([&] {
    Config c = Config::load(path, overrides, vpump_schema());
    for (const auto& k : vpump_schema().keys()) {
      // The typed readers a solver uses, on every key (most of them reject most
      // values: each rejection is one InputError, so only the distinct parsers).
      (void)c.text(k.key);
      (void)c.origin(k.key);
      accept_input_error([&] { (void)c.real_in(k.key, 0.0, 1.0); });
      accept_input_error([&] { (void)c.integers(k.key); });
      accept_input_error([&] { (void)c.reals(k.key); });
    }
    (void)c.resolved_ini();
  });
  return 0;
}
