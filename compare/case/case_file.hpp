// Reading, validating and writing case files (TOML). Unknown keys, wrong types and out-of-range
// values are errors that name the file, the key and the allowed range (the CLI exits with code 2).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"

namespace silo {

// An invalid user input. what() is the whole message: "FILE: key 'section.key': reason".
class CaseError : public std::runtime_error {
 public:
  CaseError(const std::string& file, const std::string& key, const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_, key_;
};

// One documented key of the case schema.
struct CaseKeyInfo {
  std::string section, key, type, unit, default_value, range, description;
};

// The whole text of an input file; a CaseError naming it ("cannot open the <what>") if unreadable.
std::string read_input_file(const std::filesystem::path& file, const std::string& what);

// Parses FILE, applies each "section.key=value" override (value in TOML syntax; bare words are
// taken as strings) and validates every key and range. Throws CaseError.
Case load_case(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// Same, from TOML text (tests); `origin` names the input in error messages.
Case parse_case(const std::string& toml_text, const std::string& origin,
                const std::vector<std::string>& overrides = {});

// The case as run, every key with its value (defaults included), as TOML text and as JSON.
// Floats are written as the shortest decimal that reads back to the same double.
std::string case_to_toml(const Case& c);
nlohmann::json case_to_json(const Case& c);

// What sets the case apart from the defaults: one line "section.key = value" for every schema key
// whose value differs from its default (schema order), then the [continuum.petsc] options; the
// name and description are left out. A key added later with a default that keeps the old
// behaviour leaves the text unchanged, which is what a cache key needs (solve_cache_key).
std::string case_settings_text(const Case& c);

// Whether `toml_text` (a case.toml siloflow wrote) describes the same case as `c`: compared after
// reading it back and writing it again, so that text written with another number formatting or
// before a key was added (its default then) still matches. Unreadable text does not match.
bool same_case_text(const std::string& toml_text, const Case& c);

// One value for the schema key `key` ("section.key") given as TOML value text ("0.3", "\"clamp\""),
// checked as a case file checks it (type, then range or choices; integers accepted for reals) and
// returned typed (a real as a double). Sweeps check their varied values with it before anything
// runs. Throws CaseError(origin, where, reason), the reason naming the key and the value; a key
// the schema does not know is an error too.
nlohmann::json checked_case_value(const std::string& key, const std::string& value_toml,
                                  const std::string& origin, const std::string& where);

// Sets `values` ({"rheology.mu_2": 0.75, "rheology.model": "nonlocal"}, JSON numbers, strings or
// booleans) on `c`, each checked as a case file's key is (type, range, choices), then the
// cross-key rules. Throws CaseError(origin, key, reason).
void apply_case_values(Case& c, const nlohmann::json& values, const std::string& origin);

// The keys of the [rheology] block file FILE (a calibration's rheology.toml; a directory stands
// for its rheology.toml) as {"rheology.KEY": value}, each checked like a case key. A missing or
// unreadable file, another section, a key that is not a rheology key (`from` included: no chains)
// or a bad value throws CaseError(origin, key_name, "FILE: reason").
nlohmann::json read_rheology_block(const std::filesystem::path& file, const std::string& origin,
                                   const std::string& key_name = "rheology.from");

// Every key of the schema, for docs/cases.md and `siloflow check --keys`.
const std::vector<CaseKeyInfo>& case_schema();

}  // namespace silo
