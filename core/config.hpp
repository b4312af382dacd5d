#pragma once
// The typed INI configuration of docs/configuration.md.
//
// A Schema lists every section.key a program understands, with its default and
// a one-line description. Config reads an INI file against it, applies
// `--set SECTION.KEY=VALUE` overrides, and hands out typed values. Anything
// unknown or malformed raises InputError (exit 2) with a message naming the
// file and line (or the --set), the key, the value, and what is accepted.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vpump {

struct KeySpec {
  std::string key;          // "section.name"
  std::string default_value;
  std::string description;  // written as a comment into config.resolved.ini
};

class Schema {
 public:
  Schema& add(std::string key, std::string default_value, std::string description);
  [[nodiscard]] const KeySpec* find(const std::string& key) const;
  [[nodiscard]] bool has_section(const std::string& section) const;
  [[nodiscard]] std::vector<std::string> keys_in(const std::string& section) const;
  [[nodiscard]] std::vector<std::string> sections() const;
  [[nodiscard]] const std::vector<KeySpec>& keys() const { return keys_; }

 private:
  std::vector<KeySpec> keys_;
};

class Config {
 public:
  /// Reads `path` against `schema`, then applies each "section.key=value" of `overrides`.
  static Config load(const std::string& path, const std::vector<std::string>& overrides, const Schema& schema);
  /// A configuration of defaults only, plus overrides (used by tests and tools).
  static Config from_overrides(const std::vector<std::string>& overrides, const Schema& schema);

  [[nodiscard]] double real(const std::string& key) const;
  /// A real that must satisfy lo < value (or lo <= value with closed_low) and value <= hi.
  [[nodiscard]] double real_in(const std::string& key, double lo, double hi, bool closed_low = false) const;
  [[nodiscard]] double positive(const std::string& key) const;
  [[nodiscard]] long integer(const std::string& key) const;
  [[nodiscard]] std::vector<long> integers(const std::string& key) const;
  [[nodiscard]] std::vector<double> reals(const std::string& key) const;
  [[nodiscard]] std::string text(const std::string& key) const;
  [[nodiscard]] std::string choice(const std::string& key, const std::vector<std::string>& accepted) const;
  /// True if the value is the word "auto" (a derived default).
  [[nodiscard]] bool is_auto(const std::string& key) const;

  /// Records the value actually used for a derived ("auto") key.
  void resolve(const std::string& key, const std::string& value);
  /// Every key with the value used ("section.key", value), in schema order.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> entries() const;
  /// Every key with the value used, sections in schema order, commented.
  [[nodiscard]] std::string resolved_ini() const;
  /// Where a key's value came from: "FILE:LINE", "--set" or "default".
  [[nodiscard]] std::string origin(const std::string& key) const;

  /// Raise an InputError that names the key, its origin and value, and what is accepted.
  [[noreturn]] void reject(const std::string& key, const std::string& accepted) const;

 private:
  struct Value {
    std::string text;
    std::string origin;
  };
  const Value& value(const std::string& key) const;
  void set(const std::string& key, const std::string& text, const std::string& origin);
  void apply_overrides(const std::vector<std::string>& overrides);

  const Schema* schema_ = nullptr;
  std::map<std::string, Value> values_;
};

}  // namespace vpump
