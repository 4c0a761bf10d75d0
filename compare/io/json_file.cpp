#include "compare/io/json_file.hpp"

#include <fstream>
#include <stdexcept>

namespace silo {

nlohmann::json read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot be opened");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file.string() + ": cannot parse: " + e.what());
  }
}

}  // namespace silo
