#pragma once
// summary.json and other small JSON files, written atomically (temp + rename).
#include <nlohmann/json.hpp>
#include <string>

namespace vpump {

void write_json(const std::string& path, const nlohmann::json& value);
/// Writes text to `path` through a temporary file and a rename.
void write_text(const std::string& path, const std::string& text);

}  // namespace vpump
