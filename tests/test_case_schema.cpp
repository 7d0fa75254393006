// harness/case_schema: the table covers exactly the keys case_to_json writes, and every range
// it documents is the one validate_case enforces (each bound probed through apply_set on
// both sides; an open side accepts a far value); the generated Markdown names every key.
#include "case_schema.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "case_io.hpp"
#include "errors.hpp"

namespace {

using nlohmann::json;
using slosh::CaseKeySpec;

std::string shortest(double x) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

const json& default_at(const json& j, const std::string& path) {
  const auto dot = path.find('.');
  return j.at(path.substr(0, dot)).at(path.substr(dot + 1));
}

/// Whether `--set path=value` is accepted on the spec's probe case; a rejection must name
/// the key.
bool accepts(const CaseKeySpec& s, const std::string& value) {
  slosh::Case c = slosh::builtin_case(s.probe_case.empty() ? "water-forced" : s.probe_case);
  try {
    slosh::apply_set(c, s.path + "=" + value);
    return true;
  } catch (const slosh::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(s.path), std::string::npos) << e.what();
    return false;
  }
}

/// The field's JSON kind on water-forced: integer fields step by 1, lists are probed with
/// one entry.
struct Kind {
  bool integer = false;
  bool list = false;
};

Kind kind_of(const CaseKeySpec& s) {
  const json j = slosh::case_to_json(slosh::builtin_case("water-forced"));
  const json& v = default_at(j, s.path);
  const json& x = v.is_array() ? v.at(0) : v;
  return {x.is_number_integer(), v.is_array()};
}

std::string literal(const Kind& k, double x) {
  const std::string text = k.integer ? std::to_string(std::llround(x)) : shortest(x);
  return k.list ? "[" + text + "]" : text;
}

TEST(CaseSchema, CoversExactlyTheKeysACaseHas) {
  const json j = slosh::case_to_json(slosh::Case{});
  std::set<std::string> written;
  for (const auto& [group, value] : j.items()) {
    if (!value.is_object()) continue;  // "schema", "name"
    for (const auto& [key, unused] : value.items()) written.insert(group + "." + key);
  }
  std::set<std::string> documented;
  for (const CaseKeySpec& s : slosh::case_key_specs()) {
    EXPECT_TRUE(documented.insert(s.path).second) << "documented twice: " << s.path;
    EXPECT_FALSE(s.meaning.empty()) << s.path;
  }
  EXPECT_EQ(documented, written);
}

TEST(CaseSchema, DocumentedBoundsAreTheEnforcedOnes) {
  for (const CaseKeySpec& s : slosh::case_key_specs()) {
    SCOPED_TRACE(s.path + ": " + slosh::case_key_range(s));
    const Kind k = kind_of(s);
    auto step = [&](double at) { return k.integer ? 1.0 : 1e-6 * std::max(1.0, std::fabs(at)); };
    if (s.lo) {
      const double lo = s.lo->value;
      EXPECT_FALSE(accepts(s, literal(k, lo - step(lo))));
      EXPECT_EQ(accepts(s, literal(k, lo)), s.lo->inclusive);
      if (!s.hi || s.hi->value > lo) {
        EXPECT_TRUE(accepts(s, literal(k, lo + step(lo))));
      }
    }
    if (s.hi) {
      const double hi = s.hi->value;
      EXPECT_FALSE(accepts(s, literal(k, hi + step(hi))));
      EXPECT_EQ(accepts(s, literal(k, hi)), s.hi->inclusive);
      if (!s.lo || s.lo->value < hi) {
        EXPECT_TRUE(accepts(s, literal(k, hi - step(hi))));
      }
    }
    // An open side is open: a far value is accepted (unless another key limits it).
    const json defaults = slosh::case_to_json(slosh::Case{});
    const json& v = default_at(defaults, s.path);
    if (s.condition.empty() && s.choices.empty() && (v.is_number() || v.is_array())) {
      const double from = s.lo ? s.lo->value : (s.hi ? s.hi->value : 0.0);
      if (!s.hi && !v.is_number_unsigned()) {
        EXPECT_TRUE(accepts(s, literal(k, from + 1e6)));
      }
      if (!s.lo && !v.is_number_unsigned()) {
        EXPECT_TRUE(accepts(s, literal(k, from - 1e6)));
      }
    }
  }
}

TEST(CaseSchema, ChoicesAreTheAcceptedStrings) {
  int choice_keys = 0;
  for (const CaseKeySpec& s : slosh::case_key_specs()) {
    if (s.choices.empty()) continue;
    SCOPED_TRACE(s.path);
    ++choice_keys;
    slosh::Case c = slosh::builtin_case("water-forced");
    slosh::apply_set(c, "motion.file=motion.csv");  // what motion.law = file needs
    for (const std::string& choice : s.choices) {
      slosh::Case probe = c;
      EXPECT_NO_THROW(slosh::apply_set(probe, s.path + "=" + choice)) << choice;
    }
    EXPECT_FALSE(accepts(s, "no-such-choice"));
    // The error lists the accepted strings: the documented list is complete.
    try {
      slosh::apply_set(c, s.path + "=no-such-choice");
    } catch (const slosh::InputError& e) {
      std::string listed;
      for (const std::string& x : s.choices) listed += (listed.empty() ? "" : ", ") + ("\"" + x + "\"");
      EXPECT_NE(std::string(e.what()).find("one of " + listed + ","), std::string::npos) << e.what();
    }
  }
  EXPECT_GE(choice_keys, 3);  // fluid.wall, numerics.integrator, motion.law
}

TEST(CaseSchema, MarkdownNamesEveryKeyAndBuiltIn) {
  const std::string md = slosh::case_schema_markdown();
  for (const CaseKeySpec& s : slosh::case_key_specs()) {
    EXPECT_NE(md.find("| `" + s.path + "` |"), std::string::npos) << s.path;
  }
  for (const std::string& name : slosh::builtin_case_names()) {
    EXPECT_NE(md.find("| `" + name + "` |"), std::string::npos) << name;
  }
  // oil-forced differs in its fluid; the table says so with the value.
  EXPECT_NE(md.find("`fluid.rho0` `900.0`"), std::string::npos);
}

}  // namespace
