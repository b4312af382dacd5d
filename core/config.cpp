// Typed INI configuration; see config.hpp. Parsing of the file is inih's.
#include "core/config.hpp"

#include <ini.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fmt/format.h>
#include <sstream>

#include "core/error.hpp"

namespace vpump {

namespace {

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

/// `text` as '; ' comment lines of at most about 100 characters, split at
/// spaces (a resolved INI must read back through inih's line buffer).
std::string comment_lines(const std::string& text) {
  std::string out, line;
  std::istringstream words(text);
  std::string word;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > 100) {
      out += "; " + line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + "; " + line + "\n";
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string section_of(const std::string& key) { return key.substr(0, key.find('.')); }

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::optional<double> parse_double(const std::string& word) {
  double v = 0.0;
  const char* first = word.data();
  const char* last = word.data() + word.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long> parse_long(const std::string& word) {
  long v = 0;
  const char* first = word.data();
  const char* last = word.data() + word.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last) return std::nullopt;
  return v;
}

struct ParseState {
  Config* config;
  const Schema* schema;
  std::string path;
  std::string error;
  std::map<std::string, std::string>* seen;
  std::FILE* file = nullptr;
  int line = 0;  // counted by the reader: Debian's inih has no line numbers in the handler
};

}  // namespace

Schema& Schema::add(std::string key, std::string default_value, std::string description) {
  keys_.push_back({std::move(key), std::move(default_value), std::move(description)});
  return *this;
}

const KeySpec* Schema::find(const std::string& key) const {
  for (const auto& k : keys_)
    if (k.key == key) return &k;
  return nullptr;
}

bool Schema::has_section(const std::string& section) const {
  return std::any_of(keys_.begin(), keys_.end(), [&](const KeySpec& k) { return section_of(k.key) == section; });
}

std::vector<std::string> Schema::keys_in(const std::string& section) const {
  std::vector<std::string> out;
  for (const auto& k : keys_)
    if (section_of(k.key) == section) out.push_back(k.key.substr(section.size() + 1));
  return out;
}

std::vector<std::string> Schema::sections() const {
  std::vector<std::string> out;
  for (const auto& k : keys_) {
    const auto s = section_of(k.key);
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

void Config::set(const std::string& key, const std::string& text, const std::string& origin) {
  values_[key] = Value{text, origin};
}

Config Config::from_overrides(const std::vector<std::string>& overrides, const Schema& schema) {
  Config c;
  c.schema_ = &schema;
  for (const auto& k : schema.keys()) c.set(k.key, k.default_value, "default");
  c.apply_overrides(overrides);
  return c;
}

Config Config::load(const std::string& path, const std::vector<std::string>& overrides, const Schema& schema) {
  Config c;
  c.schema_ = &schema;
  for (const auto& k : schema.keys()) c.set(k.key, k.default_value, "default");

  std::FILE* file = std::fopen(path.c_str(), "r");
  if (!file) throw InputError(fmt::format("{}: cannot open configuration file (a readable INI file is expected)", path));
  std::map<std::string, std::string> seen;
  ParseState state{&c, &schema, path, {}, &seen, file, 0};
  // inih reads one line per reader call, so the reader keeps the line number.
  // A line longer than inih's buffer would come back in pieces, each parsed as a
  // line of its own: refuse it instead.
  auto reader = [](char* str, int num, void* user) -> char* {
    auto* st = static_cast<ParseState*>(user);
    char* got = std::fgets(str, num, st->file);
    if (!got) return nullptr;
    ++st->line;
    const std::size_t len = std::strlen(got);
    if (len + 1 == static_cast<std::size_t>(num) && got[len - 1] != '\n' && !std::feof(st->file)) {
      st->error = fmt::format("{}:{}: line longer than {} characters; accepted: shorter lines (a long comment can be "
                              "split over several ';' lines)", st->path, st->line, num - 2);
      return nullptr;
    }
    return got;
  };
  // inih calls the handler once per key; returning 0 stops the parse.
  auto handler = [](void* user, const char* section, const char* name, const char* value) -> int {
    auto* st = static_cast<ParseState*>(user);
    const int lineno = st->line;
    const std::string sec = section;
    const std::string where = fmt::format("{}:{}", st->path, lineno);
    if (!st->schema->has_section(sec)) {
      st->error = fmt::format("{}: unknown section [{}]; accepted sections: {}", where, sec, join(st->schema->sections()));
      return 0;
    }
    if (name == nullptr) return 1;  // a bare section header
    const std::string key = sec + "." + name;
    if (!st->schema->find(key)) {
      st->error = fmt::format("{}: unknown key '{}' in [{}]; accepted keys: {}", where, name, sec, join(st->schema->keys_in(sec)));
      return 0;
    }
    if (auto it = st->seen->find(key); it != st->seen->end()) {
      st->error = fmt::format("{}: key {} given twice (first at {}); each key may appear once", where, key, it->second);
      return 0;
    }
    (*st->seen)[key] = where;
    st->config->set(key, trim(value), where);
    return 1;
  };
  const int rc = ini_parse_stream(+reader, &state, +handler, &state);
  std::fclose(file);
  if (!state.error.empty()) throw InputError(state.error);
  if (rc < 0) throw InputError(fmt::format("{}: cannot read configuration file", path));
  if (rc > 0)
    throw InputError(fmt::format("{}:{}: malformed line; expected '[section]', 'key = value' or a ';' comment", path, rc));
  c.apply_overrides(overrides);
  return c;
}

void Config::apply_overrides(const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq)
      throw InputError(fmt::format("--set {}: expected SECTION.KEY=VALUE", o));
    const std::string key = trim(o.substr(0, eq));
    const std::string sec = section_of(key);
    if (!schema_->has_section(sec))
      throw InputError(fmt::format("--set {}: unknown section [{}]; accepted sections: {}", o, sec, join(schema_->sections())));
    if (!schema_->find(key))
      throw InputError(fmt::format("--set {}: unknown key '{}' in [{}]; accepted keys: {}", o, key.substr(sec.size() + 1), sec,
                                   join(schema_->keys_in(sec))));
    set(key, trim(o.substr(eq + 1)), "--set");
  }
}

const Config::Value& Config::value(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) throw std::logic_error("vpump: key not in schema: " + key);
  return it->second;
}

std::string Config::origin(const std::string& key) const { return value(key).origin; }

void Config::reject(const std::string& key, const std::string& accepted) const {
  const auto& v = value(key);
  throw InputError(fmt::format("{}: {} = '{}' is invalid; accepted: {}", v.origin, key, v.text, accepted));
}

bool Config::is_auto(const std::string& key) const { return value(key).text == "auto"; }

double Config::real(const std::string& key) const {
  const auto words = split_words(value(key).text);
  if (words.size() != 1) reject(key, "one finite number");
  const auto v = parse_double(words[0]);
  if (!v) reject(key, "a finite number");
  return *v;
}

double Config::real_in(const std::string& key, double lo, double hi, bool closed_low) const {
  const double v = real(key);
  const bool ok = (closed_low ? v >= lo : v > lo) && v <= hi;
  if (!ok) reject(key, fmt::format("a number in {}{}, {}]", closed_low ? "[" : "(", lo, hi));
  return v;
}

double Config::positive(const std::string& key) const {
  const double v = real(key);
  if (!(v > 0.0)) reject(key, "a positive finite number");
  return v;
}

long Config::integer(const std::string& key) const {
  const auto words = split_words(value(key).text);
  if (words.size() != 1) reject(key, "one integer");
  const auto v = parse_long(words[0]);
  if (!v) reject(key, "an integer");
  return *v;
}

std::vector<long> Config::integers(const std::string& key) const {
  std::vector<long> out;
  for (const auto& w : split_words(value(key).text)) {
    const auto v = parse_long(w);
    if (!v) reject(key, "integers separated by spaces");
    out.push_back(*v);
  }
  return out;
}

std::vector<double> Config::reals(const std::string& key) const {
  std::vector<double> out;
  for (const auto& w : split_words(value(key).text)) {
    const auto v = parse_double(w);
    if (!v) reject(key, "finite numbers separated by spaces");
    out.push_back(*v);
  }
  return out;
}

std::string Config::text(const std::string& key) const { return value(key).text; }

std::string Config::choice(const std::string& key, const std::vector<std::string>& accepted) const {
  const auto& t = value(key).text;
  if (std::find(accepted.begin(), accepted.end(), t) == accepted.end()) reject(key, "one of " + join(accepted));
  return t;
}

void Config::resolve(const std::string& key, const std::string& text) {
  auto& v = values_.at(key);
  v.text = text;
}

std::vector<std::pair<std::string, std::string>> Config::entries() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& spec : schema_->keys()) out.emplace_back(spec.key, value(spec.key).text);
  return out;
}

std::string Config::resolved_ini() const {
  std::string out = "; every key with the value actually used (written by vpump)\n";
  for (const auto& section : schema_->sections()) {
    out += fmt::format("\n[{}]\n", section);
    for (const auto& name : schema_->keys_in(section)) {
      const std::string key = section + "." + name;
      const auto* spec = schema_->find(key);
      const auto& v = value(key);
      out += comment_lines(fmt::format("{} (from {})", spec->description, v.origin));
      out += fmt::format("{} = {}\n", name, v.text);
    }
  }
  return out;
}

}  // namespace vpump
