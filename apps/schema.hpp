#pragma once
// Every INI key vpump understands (docs/configuration.md), with defaults and the
// comment written beside it into config.resolved.ini.
#include "core/config.hpp"

namespace vpump {

const Schema& vpump_schema();

}  // namespace vpump
