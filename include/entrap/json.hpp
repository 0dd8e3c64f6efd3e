// The JSON type of run.json, metrics.json and resolved scenarios
// (nlohmann-json, header-only; a public dependency of entrap::core).
#pragma once

#include <nlohmann/json.hpp>

namespace entrap {
// JSON with keys kept in the order they were written.
using Json = nlohmann::ordered_json;
}  // namespace entrap
