#pragma once
// Error types that carry the exit status of docs/guide.md:
// 2 for invalid input, 3 for a numerical failure.
#include <stdexcept>
#include <string>

namespace vpump {

/// Invalid configuration, command line or unreadable file. Exit status 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A value that is not finite, the Mach limit exceeded, a marker leaving the box. Exit status 3.
class NumericalError : public std::runtime_error {
 public:
  explicit NumericalError(const std::string& what) : std::runtime_error(what) {}
};

inline constexpr int exit_input_error = 2;
inline constexpr int exit_numerical_error = 3;

}  // namespace vpump
