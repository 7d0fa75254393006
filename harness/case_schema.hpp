// The reference of the case keys: unit, allowed range and meaning of every field that
// case_to_json writes, and docs/cases.md generated from it (`slosh-study show --schema`).
// The ranges here are those validate_case enforces; tests/test_case_schema.cpp probes each
// bound through apply_set and checks that the table covers exactly the written fields.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace slosh {

/// One end of an allowed interval.
struct SchemaBound {
  double value = 0;
  bool inclusive = true;
};

struct CaseKeySpec {
  std::string path;  // "numerics.N"
  std::string unit;  // "m", "Pa s", "-" (dimensionless), "" for names, flags and choices
  std::optional<SchemaBound> lo, hi;  // the fixed bounds validate_case enforces
  std::string condition;  // a range that depends on other keys, in words; "" when none
  std::vector<std::string> choices;  // the accepted strings of a choice key
  std::string probe_case;  // the built-in case on which the bounds hold (water-forced if "")
  std::string meaning;
};

/// Every case key, in the order of solver/case.hpp.
const std::vector<CaseKeySpec>& case_key_specs();

/// The allowed range of a key as text, e.g. ">= 4 and <= 2000"; "any" when unbounded.
std::string case_key_range(const CaseKeySpec& spec);

/// docs/cases.md: every key with its water-forced default, unit, range and meaning, and for
/// each built-in case the keys in which it differs from water-forced.
std::string case_schema_markdown();

}  // namespace slosh
