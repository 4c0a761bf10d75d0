// Reading the JSON files siloflow writes (summaries, sweep.json, fits.json).
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

namespace silo {

// The parsed content of `file`. Throws std::runtime_error naming the file when it cannot be
// opened or is not valid JSON.
nlohmann::json read_json_file(const std::filesystem::path& file);

}  // namespace silo
