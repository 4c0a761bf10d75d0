// Parsing TOML input files (cases, sweeps) with syntax errors as CaseError naming the line.
#pragma once

#include <string>

#include <toml++/toml.h>

namespace silo {

// Parses `text`; a syntax error throws CaseError(origin, "line L, column C", description).
toml::table parse_toml_input(const std::string& text, const std::string& origin);

}  // namespace silo
