// A [rheology] block file (the rheology.toml a calibration writes) read as case keys: what
// `[rheology] from` applies to a case (case_file.cpp) and what `run --calibrated` takes from a
// model's cell calibration.
#include <sstream>

#include "compare/case/case_file.hpp"
#include "compare/case/toml_input.hpp"

namespace silo {

nlohmann::json read_rheology_block(const std::filesystem::path& file, const std::string& origin,
                                   const std::string& key_name) {
  // A calibration directory (DIR/calibration/MODEL) names its rheology.toml.
  const std::filesystem::path path = std::filesystem::is_directory(file) ? file / "rheology.toml" : file;
  auto fail = [&](const std::string& reason) { throw CaseError(origin, key_name, path.string() + ": " + reason); };
  if (!std::filesystem::is_regular_file(path))
    fail(std::filesystem::is_directory(file)
             ? "no rheology.toml in this directory (a cell calibration writes its own in cells/)"
             : "no such file");
  toml::table root;
  try {
    root = parse_toml_input(read_input_file(path, "rheology file"), path.string());
  } catch (const CaseError& e) {
    fail(e.what());
  }
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [section, node] : root) {
    if (section.str() != "rheology" || !node.is_table())
      fail("holds [" + std::string(section.str()) + "]; only a [rheology] block can be applied");
    for (const auto& [key, value] : *node.as_table()) {
      const std::string name = "rheology." + std::string(key.str());
      if (key.str() == "from") fail("a rheology file cannot name another (" + name + ")");
      std::ostringstream text;  // the value as TOML text: toml++ prints doubles with 17 digits, exact
      value.visit([&](const auto& v) { text << v; });
      try {
        values[name] = checked_case_value(name, text.str(), path.string(), name);
      } catch (const CaseError& e) {
        fail(std::string(e.what()).substr(path.string().size() + 2));  // the reason, without the file again
      }
    }
  }
  return values;
}

}  // namespace silo
