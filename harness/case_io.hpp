// Case files: JSON <-> slosh::Case, with defaults for every field, and validation whose
// messages name the key path (e.g. "numerics.N: must be >= 4, got 0").
#pragma once
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "case.hpp"

namespace slosh {

/// The fully resolved case as JSON (every field present).
nlohmann::json case_to_json(const Case& c);

/// Reads a case: starts from the defaults of `base` (the built-in case named by the
/// file's optional "base" key, else water-forced), overrides the fields present, rejects
/// unknown keys, wrong types and out-of-range values with InputError naming the key path.
/// `source` names the file in messages.
Case case_from_json(const nlohmann::json& j, const std::string& source);

/// Applies one `--set key.path=value` override; the value is parsed as JSON when it is
/// valid JSON, else as a string, and type-checked against the field. Throws InputError.
void apply_set(Case& c, const std::string& assignment);

/// Range checks of the whole case (also called by case_from_json and apply_set).
void validate_case(const Case& c);

std::vector<std::string> builtin_case_names();
/// Throws InputError for an unknown name.
Case builtin_case(const std::string& name);

/// A built-in name or the path of a case JSON file. A file without "name" is named after the
/// file (its name without .json), or `name_given` where given (the name a --set will assign:
/// a file name that cannot name a case is then no error).
Case load_case(const std::string& name_or_path,
               const std::optional<std::string>& name_given = std::nullopt);

/// The value of the last "name=VALUE" among --set assignments, if any.
std::optional<std::string> name_in_sets(const std::vector<std::string>& sets);

}  // namespace slosh
