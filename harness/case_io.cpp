// Case files: JSON <-> slosh::Case (INTERFACE.md "Case files").
// One table of fields (visit_fields) drives writing, reading, --set and the finiteness
// check, so the key paths cannot drift between them. Range checks are in validate_case.
#include "case_io.hpp"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <type_traits>
#include <utility>

#include "errors.hpp"

namespace slosh {
namespace {

using nlohmann::json;

constexpr const char* kSchema = "slosh-study.case/1";

// ---- enums, written as strings ------------------------------------------------------------

template <class E>
struct EnumName {
  E value;
  const char* name;
};

constexpr EnumName<WallCondition> kWallNames[] = {
    {WallCondition::FreeSlip, "free-slip"},
    {WallCondition::NoSlip, "no-slip"},
};

constexpr EnumName<Integrator> kIntegratorNames[] = {
    {Integrator::RK4, "rk4"},
    {Integrator::ARK3, "ark3"},
    {Integrator::ARK4, "ark4"},
    {Integrator::ARK5, "ark5"},
};
constexpr EnumName<MotionLawKind> kLawNames[] = {
    {MotionLawKind::DampedCosine, "damped-cosine"},
    {MotionLawKind::File, "file"},
    {MotionLawKind::Coupled, "coupled"},
    {MotionLawKind::None, "none"},
};

const auto& enum_table(WallCondition) { return kWallNames; }
const auto& enum_table(MotionLawKind) { return kLawNames; }
const auto& enum_table(Integrator) { return kIntegratorNames; }

template <class E>
const char* enum_to_string(E value) {
  for (const auto& e : enum_table(value)) {
    if (e.value == value) return e.name;
  }
  return "?";
}

// ---- the field table ------------------------------------------------------------------------

constexpr const char* kGroups[] = {"tank", "fluid",    "numerics", "motion",
                                   "time", "ensemble", "balance"};

bool is_group(const std::string& name) {
  for (const char* g : kGroups) {
    if (name == g) return true;
  }
  return false;
}

/// Calls v(group, key, field) for every field of the groups, in the order of case.hpp.
/// CaseT is Case or const Case.
template <class CaseT, class Visitor>
void visit_fields(CaseT& c, Visitor&& v) {
  auto& t = c.tank;
  v("tank", "L", t.L);
  v("tank", "D", t.D);
  v("tank", "W", t.W);
  v("tank", "fill_height", t.fill_height);
  v("tank", "meniscus_height", t.meniscus_height);
  v("tank", "meniscus_angle_deg", t.meniscus_angle_deg);
  v("tank", "periodic", t.periodic);
  v("tank", "vortex_U", t.vortex_U);

  auto& f = c.fluid;
  v("fluid", "name", f.name);
  v("fluid", "rho0", f.rho0);
  v("fluid", "mu", f.mu);
  v("fluid", "c0", f.c0);
  v("fluid", "g", f.g);
  v("fluid", "wall", f.wall);

  auto& n = c.numerics;
  v("numerics", "N", n.N);
  v("numerics", "support_over_dr", n.support_over_dr);
  v("numerics", "C_S", n.C_S);
  v("numerics", "C_delta", n.C_delta);
  v("numerics", "viscosity", n.viscosity);
  v("numerics", "turbulence", n.turbulence);
  v("numerics", "density_diffusion", n.density_diffusion);
  v("numerics", "shifting", n.shifting);
  v("numerics", "shifting_u_div_du", n.shifting_u_div_du);
  v("numerics", "shift_R", n.shift_R);
  v("numerics", "shift_n", n.shift_n);
  v("numerics", "shift_U", n.shift_U);
  v("numerics", "shift_cap", n.shift_cap);
  v("numerics", "shift_cap_knee", n.shift_cap_knee);
  v("numerics", "fs_lambda_surface", n.fs_lambda_surface);
  v("numerics", "fs_lambda_layer", n.fs_lambda_layer);
  v("numerics", "fs_blend_surface", n.fs_blend_surface);
  v("numerics", "fs_blend_layer", n.fs_blend_layer);
  v("numerics", "shift_relax", n.shift_relax);
  v("numerics", "tensile_control", n.tensile_control);
  v("numerics", "wall_reflection", n.wall_reflection);
  v("numerics", "wall_hydrostatic", n.wall_hydrostatic);
  v("numerics", "lambda_renorm", n.lambda_renorm);
  v("numerics", "integrator", n.integrator);
  v("numerics", "implicit_tolerance", n.implicit_tolerance);
  v("numerics", "implicit_max_iterations", n.implicit_max_iterations);
  v("numerics", "implicit_restart", n.implicit_restart);
  v("numerics", "implicit_shifting", n.implicit_shifting);
  v("numerics", "error_per_period", n.error_per_period);
  v("numerics", "cfl", n.cfl);
  v("numerics", "visc_factor", n.visc_factor);
  v("numerics", "delta_factor", n.delta_factor);
  v("numerics", "force_factor", n.force_factor);
  v("numerics", "dt_fixed", n.dt_fixed);
  v("numerics", "dt_collapse", n.dt_collapse);
  v("numerics", "reorder_every", n.reorder_every);
  v("numerics", "neighbour_skin", n.neighbour_skin);

  auto& m = c.motion;
  v("motion", "law", m.law);
  v("motion", "A", m.A);
  v("motion", "f", m.f);
  v("motion", "sigma", m.sigma);
  v("motion", "file", m.file);
  v("motion", "m_s", m.m_s);
  v("motion", "K", m.K);
  v("motion", "B0", m.B0);
  v("motion", "B1", m.B1);
  v("motion", "y0", m.y0);
  v("motion", "v0", m.v0);
  v("motion", "sign_eps", m.sign_eps);

  v("time", "periods", c.time.periods);
  v("time", "output_interval", c.time.output_interval);

  auto& e = c.ensemble;
  v("ensemble", "N_list", e.N_list);
  v("ensemble", "reps", e.reps);
  v("ensemble", "noise", e.noise);
  v("ensemble", "seed", e.seed);

  v("balance", "tolerance", c.balance.tolerance);
}

template <class T>
json to_json_value(const T& x) {
  if constexpr (std::is_enum_v<T>) {
    return enum_to_string(x);
  } else {
    return x;
  }
}

// ---- error context: a case file or one --set assignment -------------------------------------

struct Context {
  std::string source;  // file name (case file) or the key of the --set assignment
  bool is_set = false;
};

[[noreturn]] void fail(const Context& ctx, const std::string& path, const std::string& detail) {
  if (ctx.is_set) {
    // "--set numerics.N: expected integer, got string"; the path is repeated only when it
    // differs from the assigned key (an object assigned to a whole group).
    std::string where = path == ctx.source ? "" : path + ": ";
    throw InputError("--set " + ctx.source + ": " + where + detail);
  }
  throw InputError(ctx.source + ": " + path + ": " + detail);
}

[[noreturn]] void fail_unknown(const Context& ctx, const std::string& path) {
  std::string prefix = ctx.is_set ? "--set " + ctx.source : ctx.source;
  throw InputError(prefix + ": unknown key '" + path + "'");
}

/// What a wrong value is, for messages: the value itself for numbers, else its JSON type.
std::string describe(const json& v) {
  if (v.is_number()) return v.dump();
  return v.type_name();
}

// ---- typed readers: one per field type ------------------------------------------------------

void read(const Context& ctx, const std::string& path, const json& v, double& out) {
  if (!v.is_number()) fail(ctx, path, std::string("expected number, got ") + v.type_name());
  out = v.get<double>();
}

void read(const Context& ctx, const std::string& path, const json& v, int& out) {
  auto out_of_range = [&] { fail(ctx, path, "integer out of range, got " + v.dump()); };
  if (v.is_number_unsigned()) {
    auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(INT_MAX)) out_of_range();
    out = static_cast<int>(u);
  } else if (v.is_number_integer()) {
    auto s = v.get<std::int64_t>();
    if (s < INT_MIN || s > INT_MAX) out_of_range();
    out = static_cast<int>(s);
  } else if (v.is_number_float()) {
    double d = v.get<double>();
    if (!std::isfinite(d) || std::floor(d) != d)
      fail(ctx, path, "expected integer, got " + v.dump());
    if (d < INT_MIN || d > INT_MAX) out_of_range();
    out = static_cast<int>(d);
  } else {
    fail(ctx, path, std::string("expected integer, got ") + v.type_name());
  }
}

void read(const Context& ctx, const std::string& path, const json& v, std::uint64_t& out) {
  const std::string expected = "expected unsigned integer, got ";
  if (v.is_number_unsigned()) {
    out = v.get<std::uint64_t>();
  } else if (v.is_number_integer()) {  // a negative integer
    fail(ctx, path, expected + v.dump());
  } else if (v.is_number_float()) {
    double d = v.get<double>();
    if (!std::isfinite(d) || std::floor(d) != d || d < 0 || d >= 18446744073709551616.0) {
      fail(ctx, path, expected + v.dump());
    }
    out = static_cast<std::uint64_t>(d);
  } else {
    fail(ctx, path, expected + v.type_name());
  }
}

void read(const Context& ctx, const std::string& path, const json& v, bool& out) {
  if (!v.is_boolean()) fail(ctx, path, "expected boolean, got " + describe(v));
  out = v.get<bool>();
}

void read(const Context& ctx, const std::string& path, const json& v, std::string& out) {
  if (!v.is_string()) fail(ctx, path, "expected string, got " + describe(v));
  out = v.get<std::string>();
}

void read(const Context& ctx, const std::string& path, const json& v, std::vector<int>& out) {
  if (!v.is_array()) fail(ctx, path, "expected array of integers, got " + describe(v));
  std::vector<int> list;
  for (std::size_t i = 0; i < v.size(); ++i) {
    int x = 0;
    read(ctx, path + "[" + std::to_string(i) + "]", v[i], x);
    list.push_back(x);
  }
  out = std::move(list);
}

template <class E>
requires std::is_enum_v<E>
void read(const Context& ctx, const std::string& path, const json& v, E& out) {
  std::string choices;
  for (const auto& e : enum_table(out)) {
    if (!choices.empty()) choices += ", ";
    choices += '"' + std::string(e.name) + '"';
  }
  if (v.is_string()) {
    for (const auto& e : enum_table(out)) {
      if (v.get<std::string>() == e.name) {
        out = e.value;
        return;
      }
    }
  }
  std::string got = v.is_string() ? v.dump() : describe(v);
  fail(ctx, path, "expected one of " + choices + ", got " + got);
}

// ---- applying values by key path ------------------------------------------------------------

/// Sets the field group.key from v; false when there is no such field.
bool set_field(Case& c, const std::string& group, const std::string& key, const json& v,
               const Context& ctx) {
  bool found = false;
  visit_fields(c, [&](const char* g, const char* k, auto& field) {
    if (!found && group == g && key == k) {
      found = true;
      read(ctx, group + "." + key, v, field);
    }
  });
  return found;
}

void apply_group(Case& c, const std::string& group, const json& obj, const Context& ctx) {
  if (!obj.is_object()) fail(ctx, group, "expected object, got " + describe(obj));
  for (const auto& [key, value] : obj.items()) {
    if (!set_field(c, group, key, value, ctx)) fail_unknown(ctx, group + "." + key);
  }
}

/// Applies a value at a key path: "name", a whole group ("numerics", object value) or a
/// field ("numerics.N").
void apply_path(Case& c, const std::string& path, const json& v, const Context& ctx) {
  auto dot = path.find('.');
  if (dot == std::string::npos) {
    if (path == "name") {
      read(ctx, path, v, c.name);
    } else if (is_group(path)) {
      apply_group(c, path, v, ctx);
    } else if (path == "schema" || path == "base") {
      fail(ctx, path, "can only be given in a case file");
    } else {
      fail_unknown(ctx, path);
    }
    return;
  }
  std::string group = path.substr(0, dot);
  std::string key = path.substr(dot + 1);
  if (!is_group(group) || !set_field(c, group, key, v, ctx)) fail_unknown(ctx, path);
}

/// True when the key path names a string field (its --set value is taken verbatim).
bool is_string_field(const std::string& path) {
  if (path == "name") return true;
  bool result = false;
  const Case probe;
  visit_fields(probe, [&](const char* g, const char* k, const auto& field) {
    if (path == std::string(g) + "." + k) {
      result = std::is_same_v<std::remove_cvref_t<decltype(field)>, std::string>;
    }
  });
  return result;
}

// ---- validation helpers ---------------------------------------------------------------------

template <class T>
std::string num(T x) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

template <class T>
void require(bool ok, const std::string& path, const std::string& must, T got) {
  if (!ok) throw InputError(path + ": must be " + must + ", got " + num(got));
}

// ---- built-in cases -------------------------------------------------------------------------

void make_oil(Case& c) {
  c.fluid.name = "oil";
  c.fluid.rho0 = 900;
  c.fluid.mu = 4.5e-2;
  c.fluid.wall = WallCondition::NoSlip;
}

Case water_forced() { return Case{}; }

Case oil_forced() {
  Case c;
  make_oil(c);
  return c;
}

Case water_coupled() {
  Case c;
  c.motion.law = MotionLawKind::Coupled;
  return c;
}

Case oil_coupled() {
  Case c;
  make_oil(c);
  c.motion.law = MotionLawKind::Coupled;
  return c;
}

/// Water at rest in the fixed tank for 1 s: the pressure must stay hydrostatic and the
/// energy constant. Motion parameters keep their defaults so that dE stays the rig's.
Case hydrostatic() {
  Case c;
  c.motion.law = MotionLawKind::None;
  c.motion.A = 0;               // zero motion amplitude: dE falls back to E_P(0)
  c.tank.meniscus_height = 0;   // a flat surface: the menisci would collapse into waves
  c.numerics.N = 20;
  c.numerics.shifting = false;
  c.time.periods = 6.51;  // 1 s at f = 6.51 Hz
  return c;
}

/// Decaying Taylor-Green vortex in a doubly periodic 1 m box, U = 1 m/s, Re = 100.
Case taylor_green() {
  Case c;
  c.tank.periodic = true;
  c.tank.L = 1;
  c.tank.D = 1;
  c.tank.W = 1;
  c.tank.fill_height = 1;  // the whole box is fluid
  c.tank.vortex_U = 1;
  c.tank.meniscus_height = 0;
  c.fluid.name = "taylor-green";
  c.fluid.rho0 = 1;
  c.fluid.mu = 0.01;
  c.fluid.c0 = 10;
  c.fluid.g = 0;
  c.numerics.N = 50;
  c.numerics.turbulence = false;
  c.numerics.shift_U = 1;  // the vortex's velocity scale (the tank does not move)
  // The seeded lattice noise of every case (0.01 dr) is part of this one too. The exact
  // Cartesian lattice stays mirror-symmetric about every saddle and vortex line of the vortex,
  // so the shifting sum stays small while the saddle flow strains the lattice, until it
  // collapses at the four saddle points at t ~ 0.18 s (decay rate +27 % at 50 x 50; +0.3 %
  // with the noise; docs/VALIDATION.md, "Taylor–Green vortex").
  c.ensemble.noise = 0.01;
  c.motion.law = MotionLawKind::None;
  c.motion.f = 1;  // T = 1 s
  c.time.periods = 1;
  return c;
}

struct Builtin {
  const char* name;
  Case (*make)();
};

constexpr Builtin kBuiltins[] = {
    {"water-forced", water_forced}, {"oil-forced", oil_forced},   {"water-coupled", water_coupled},
    {"oil-coupled", oil_coupled},   {"hydrostatic", hydrostatic}, {"taylor-green", taylor_green},
};

std::string builtin_list() {
  std::string s;
  for (const auto& b : kBuiltins) s += (s.empty() ? "" : ", ") + std::string(b.name);
  return s;
}

bool is_builtin(const std::string& name) {
  for (const auto& b : kBuiltins) {
    if (name == b.name) return true;
  }
  return false;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

/// A parser callback that records, in `found`, the key path of the first key that appears
/// twice in one object ("fluid.rho0"; array elements as "[]"). nlohmann::json keeps the last
/// value of a repeated key without a word, so a case file edited by hand could be misread.
/// A case file nests two levels (groups, their keys) and a list in one of them; a file nested
/// deeper than this is refused while it is read (nlohmann::json would hold every level).
constexpr int kMaxCaseDepth = 16;
struct TooDeep {};

json::parser_callback_t duplicate_key_finder(std::string& found) {
  struct Level {
    std::vector<std::string> keys;  // the keys seen in this object (objects are small)
    std::string name;               // the key path of this object or array
    bool object = false;
  };
  auto levels = std::make_shared<std::vector<Level>>();
  auto pending = std::make_shared<std::string>();  // the key whose value is parsed next
  return [levels, pending, &found](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxCaseDepth) throw TooDeep{};
    const auto child_name = [&] {
      if (levels->empty()) return std::string();
      const Level& up = levels->back();
      if (!up.object) return up.name + "[]";
      return up.name.empty() ? *pending : up.name + "." + *pending;
    };
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        levels->push_back({{}, child_name(), event == json::parse_event_t::object_start});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!levels->empty()) levels->pop_back();
        break;
      case json::parse_event_t::key: {
        *pending = parsed.is_string() ? parsed.get<std::string>() : parsed.dump();
        auto& keys = levels->back().keys;
        if (std::find(keys.begin(), keys.end(), *pending) != keys.end()) {
          if (found.empty()) found = child_name();
        } else {
          keys.push_back(*pending);
        }
        break;
      }
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
}

/// nlohmann's message without its "[json.exception.parse_error.101] " tag.
std::string parse_message(const std::string& what) {
  std::string s = first_line(what);
  if (!s.empty() && s[0] == '[') {
    auto close = s.find("] ");
    if (close != std::string::npos) s = s.substr(close + 2);
  }
  return s;
}

}  // namespace

// ---- public interface -----------------------------------------------------------------------

nlohmann::json case_to_json(const Case& c) {
  json j = json::object();
  j["schema"] = kSchema;
  j["name"] = c.name;
  for (const char* g : kGroups) j[g] = json::object();
  visit_fields(
      c, [&](const char* g, const char* k, const auto& field) { j[g][k] = to_json_value(field); });
  return j;
}

Case case_from_json(const nlohmann::json& j, const std::string& source) {
  const Context ctx{source, false};
  if (!j.is_object()) {
    throw InputError(source + ": expected a JSON object at the top level, got " + describe(j));
  }
  std::string base = "water-forced";
  if (auto it = j.find("base"); it != j.end()) {
    read(ctx, "base", *it, base);
    if (!is_builtin(base)) {
      fail(ctx, "base", "unknown built-in case '" + base + "' (built-ins: " + builtin_list() + ")");
    }
  }
  if (auto it = j.find("schema"); it != j.end()) {
    if (!it->is_string() || it->get<std::string>() != kSchema) {
      std::string got = it->is_string() ? it->dump() : describe(*it);
      fail(ctx, "schema", std::string("expected \"") + kSchema + "\", got " + got);
    }
  }
  Case c = builtin_case(base);
  for (const auto& [key, value] : j.items()) {
    if (key == "base" || key == "schema") continue;
    if (key == "name") {
      read(ctx, key, value, c.name);
    } else if (is_group(key)) {
      apply_group(c, key, value, ctx);
    } else {
      fail_unknown(ctx, key);
    }
  }
  try {
    validate_case(c);
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return c;
}

void apply_set(Case& c, const std::string& assignment) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos) {
    throw InputError("--set " + assignment + ": expected key.path=value");
  }
  std::string key = assignment.substr(0, eq);
  std::string raw = assignment.substr(eq + 1);
  if (key.empty()) {
    throw InputError("--set " + assignment + ": empty key, expected key.path=value");
  }
  // the value as JSON (a number, true, an object for a whole group), else the text itself; an
  // object is read as strictly as a case file (no key twice, no deep nesting)
  json value;
  bool parsed = true;
  std::string duplicate;
  // a string key takes its text as it is, unless given as a JSON string ("...")
  const bool string_key = is_string_field(key);
  if (string_key && (raw.empty() || raw.front() != '"')) {
    parsed = false;
  } else {
    try {
      value = json::parse(raw, duplicate_key_finder(duplicate));
    } catch (const TooDeep&) {
      throw InputError("--set " + key + ": the value is nested deeper than " +
                       std::to_string(kMaxCaseDepth) + " levels");
    } catch (const json::out_of_range&) {  // a number past double's range (1e400)
      if (!string_key) {
        throw InputError("--set " + assignment + ": " + key +
                         ": number out of range of a double");
      }
      parsed = false;
    } catch (const json::exception&) {
      parsed = false;
    }
  }
  if (parsed && !duplicate.empty()) {
    throw InputError("--set " + key + ": " + key + "." + duplicate +
                     ": given twice in one object (JSON keys must be unique)");
  }
  if (!parsed || (string_key && !value.is_string())) value = raw;

  Case updated = c;  // c stays untouched when the assignment is rejected
  apply_path(updated, key, value, Context{key, true});
  try {
    validate_case(updated);
  } catch (const InputError& e) {
    throw InputError("--set " + assignment + ": " + e.what());
  }
  c = std::move(updated);
}

/// A text key of the case, `key` naming it in the messages: strict UTF-8 (the reports are JSON)
/// without control characters (C0, DEL, C1, the line separators, and the bidirectional
/// overrides and isolates, which reorder the text a terminal shows around them); at most 200
/// characters (a file name: 4096). The case's name, which names the default output folder
/// out/COMMAND-NAME, must also be non-empty and hold no '/' or '\\'.
enum class TextKind { Name, Label, Path };

void validate_label(const std::string& key, const std::string& value, TextKind kind) {
  const bool path_part = kind == TextKind::Name;
  const std::size_t max_characters = kind == TextKind::Path ? 4096 : 200;  // PATH_MAX
  const std::string why = kind == TextKind::Name
                              ? " (it names the default output folder out/COMMAND-NAME)"
                          : kind == TextKind::Label ? " (a label of the reports)"
                                                    : " (a file name, written into the reports)";
  const auto refuse = [&](const std::string& what) {
    throw InputError(key + ": " + what + why + ", got \"" + escaped(value, 240) + "\"");
  };
  if (value.empty() && path_part) refuse("must be non-empty");
  std::size_t characters = 0;
  for (std::size_t i = 0; i < value.size();) {
    const auto b = static_cast<unsigned char>(value[i]);
    const std::size_t len = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xe ? 3
                                                              : (b >> 3) == 0x1e ? 4 : 0;
    if (len == 0 || i + len > value.size()) refuse("not valid UTF-8");
    std::uint32_t cp = len == 1 ? b : b & (0x7f >> len);
    for (std::size_t k = 1; k < len; ++k) {
      const auto cont = static_cast<unsigned char>(value[i + k]);
      if ((cont >> 6) != 0x2) refuse("not valid UTF-8");
      cp = (cp << 6) | (cont & 0x3f);
    }
    // strict UTF-8 (as the JSON reports are written): no overlong form, no surrogate, nothing
    // past U+10FFFF
    constexpr std::uint32_t kShortest[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kShortest[len] || (cp >= 0xd800 && cp <= 0xdfff) || cp > 0x10ffff) {
      refuse("not valid UTF-8");
    }
    if (path_part && (b == '/' || b == '\\')) refuse("no '/' or '\\'");
    // C0, DEL, C1, the line and paragraph separators, the bidirectional overrides, isolates
    if (cp < 0x20 || (cp >= 0x7f && cp <= 0x9f) || cp == 0x2028 || cp == 0x2029 ||
        (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069)) {
      refuse("no control characters");
    }
    ++characters;
    i += len;
  }
  if (characters > max_characters) {
    throw InputError(key + ": at most " + std::to_string(max_characters) + " characters" + why +
                     ", got " + std::to_string(characters));
  }
}

/// x with three significant digits, for a bound computed from other keys.
std::string sig3(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

void validate_case(const Case& c) {
  validate_label("name", c.name, TextKind::Name);
  validate_label("fluid.name", c.fluid.name, TextKind::Label);
  validate_label("motion.file", c.motion.file, TextKind::Path);
  visit_fields(c, [](const char* g, const char* k, const auto& field) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(field)>, double>) {
      require(std::isfinite(field), std::string(g) + "." + k, "finite", field);
    }
  });

  const auto& t = c.tank;
  require(t.L > 0, "tank.L", "> 0", t.L);
  require(t.D > 0, "tank.D", "> 0", t.D);
  require(t.W > 0, "tank.W", "> 0", t.W);
  if (t.periodic) {
    require(t.fill_height == t.D, "tank.fill_height",
            "equal to tank.D (" + num(t.D) + ") in a periodic box", t.fill_height);
  } else {
    require(t.fill_height >= 0 && t.fill_height < t.D, "tank.fill_height",
            ">= 0 and < tank.D (" + num(t.D) + ")", t.fill_height);
  }
  require(t.vortex_U == 0 || t.periodic, "tank.vortex_U", "0 unless tank.periodic is true",
          t.vortex_U);
  require(t.meniscus_height >= 0, "tank.meniscus_height", ">= 0", t.meniscus_height);
  require(t.meniscus_angle_deg > 0 && t.meniscus_angle_deg < 90, "tank.meniscus_angle_deg",
          "> 0 and < 90", t.meniscus_angle_deg);

  const auto& f = c.fluid;
  // the densest liquid at room temperature, mercury, is 13 534 kg/m^3: far past 1e5 the
  // products of densities in the pair terms overflow (1e300 gives a non-finite balance)
  require(f.rho0 > 0 && f.rho0 <= 1e5, "fluid.rho0", "> 0 and <= 1e5", f.rho0);
  require(f.mu >= 0, "fluid.mu", ">= 0", f.mu);
  require(f.c0 > 0, "fluid.c0", "> 0", f.c0);
  require(f.g >= 0, "fluid.g", ">= 0", f.g);
  if (t.periodic) {
    // the box has no walls to hold a liquid under gravity, nor a tank to move
    require(f.g == 0, "fluid.g", "0 in a periodic box", f.g);
  } else {
    // weak compressibility: p = c0^2 (rho - rho0) compresses the liquid at rest to
    // rho0 exp(g H / c0^2) at the bottom; the model assumes a density within about 1 % of rho0
    // (c0 >= 10 sqrt(g H), Monaghan 1994), and past 10 % (c0 < 3.24 sqrt(g H)) the liquid at
    // rest is already a compressed gas (a tiny c0, or a tank of kilometres)
    const double ln_1_1 = std::log(1.1);
    const double gH = f.g * t.fill_height;
    require(gH <= ln_1_1 * f.c0 * f.c0, "fluid.c0",
            ">= sqrt(fluid.g tank.fill_height / ln 1.1) = " + sig3(std::sqrt(gH / ln_1_1)) +
                " m/s (at rest the density at the bottom, rho0 exp(g H / c0^2), at most "
                "1.1 rho0; weakly compressible: c0 >= 10 sqrt(g H))",
            f.c0);
  }

  const auto& n = c.numerics;
  require(n.N >= 4 && n.N <= 2000, "numerics.N", ">= 4 and <= 2000", n.N);
  {
    // the tank must be at least one kernel support (4 dr) long, or no particle has a full set
    // of neighbours across it
    const bool by_D = t.periodic || t.fill_height <= 0;
    const double dr = particle_spacing(c);
    require(t.L >= 4 * dr * (1 - 1e-12), "tank.L",
            ">= 4 dr, one kernel support (dr = " +
                std::string(by_D ? "tank.D" : "tank.fill_height") + " / numerics.N = " +
                num(dr) + " m)",
            t.L);
  }
  if (!t.periodic && t.fill_height > 0) {
    // the menisci (a triangle of liquid at each side wall) must stay below the roof; wider
    // than half the tank they meet and raise the whole surface, which is a valid start
    require(t.fill_height + t.meniscus_height < t.D, "tank.meniscus_height",
            "< tank.D - tank.fill_height (" + num(t.D - t.fill_height) +
                "): the menisci would reach the roof",
            t.meniscus_height);
  }
  require(n.support_over_dr == 4, "numerics.support_over_dr",
          "4 (Wendland C2 with h = 2 dr is the only kernel implemented)", n.support_over_dr);
  require(n.C_S >= 0, "numerics.C_S", ">= 0", n.C_S);
  require(n.C_delta >= 0, "numerics.C_delta", ">= 0", n.C_delta);
  require(n.shift_R >= 0, "numerics.shift_R", ">= 0", n.shift_R);
  require(n.shift_n >= 1, "numerics.shift_n", ">= 1", n.shift_n);
  require(n.shift_U >= 0, "numerics.shift_U", ">= 0", n.shift_U);
  require(n.shift_cap > 0, "numerics.shift_cap", "> 0", n.shift_cap);
  require(n.shift_cap_knee > 0 && n.shift_cap_knee <= 1, "numerics.shift_cap_knee",
          "> 0 and <= 1", n.shift_cap_knee);
  require(n.fs_lambda_surface > 0, "numerics.fs_lambda_surface", "> 0", n.fs_lambda_surface);
  require(n.fs_lambda_surface < n.fs_lambda_layer, "numerics.fs_lambda_surface",
          "< numerics.fs_lambda_layer (" + num(n.fs_lambda_layer) + ")", n.fs_lambda_surface);
  require(n.fs_lambda_layer <= 1, "numerics.fs_lambda_layer", "<= 1", n.fs_lambda_layer);
  require(n.fs_blend_surface >= 0, "numerics.fs_blend_surface", ">= 0", n.fs_blend_surface);
  require(n.fs_blend_layer >= 0, "numerics.fs_blend_layer", ">= 0", n.fs_blend_layer);
  // the two ramps must not overlap: half of each width fits between the thresholds
  const double gap = n.fs_lambda_layer - n.fs_lambda_surface;
  require(n.fs_blend_surface / 2 <= gap, "numerics.fs_blend_surface",
          "<= 2 (numerics.fs_lambda_layer - numerics.fs_lambda_surface) (" + num(2 * gap) +
              "): the ramp would pass the layer threshold",
          n.fs_blend_surface);
  require(n.fs_blend_surface / 2 + n.fs_blend_layer / 2 <= gap, "numerics.fs_blend_layer",
          "<= 2 (numerics.fs_lambda_layer - numerics.fs_lambda_surface) - "
          "numerics.fs_blend_surface (" +
              num(2 * gap - n.fs_blend_surface) +
              "): the ramps would overlap",
          n.fs_blend_layer);
  // tau at least the longest acoustic step cfl h / c0: with tau far below the step the
  // explicit part of the split carries the stiff forcing du* / tau (measured: shift_relax 0.01
  // fails the balance at the fourth step)
  require(n.shift_relax == 0 || n.shift_relax >= n.cfl, "numerics.shift_relax",
          "0 or >= numerics.cfl (" + num(n.cfl) + ")", n.shift_relax);
  require(n.shift_relax == 0 || n.integrator != Integrator::RK4, "numerics.shift_relax",
          "0 with numerics.integrator rk4 (the relaxed shifting velocity is an IMEX option)",
          n.shift_relax);
  require(n.cfl > 0 && n.cfl <= 3, "numerics.cfl", "> 0 and <= 3", n.cfl);
  require(n.visc_factor > 0, "numerics.visc_factor", "> 0", n.visc_factor);
  // a relative residual below 1e-14 is past double precision's reach: the solve cannot meet it
  require(n.implicit_tolerance >= 1e-14 && n.implicit_tolerance < 1,
          "numerics.implicit_tolerance", ">= 1e-14 and < 1", n.implicit_tolerance);
  require(n.implicit_max_iterations >= 1, "numerics.implicit_max_iterations", ">= 1",
          n.implicit_max_iterations);
  require(n.implicit_restart >= 1 && n.implicit_restart <= 200, "numerics.implicit_restart",
          ">= 1 and <= 200", n.implicit_restart);
  require(n.error_per_period >= 0 && n.error_per_period < 1, "numerics.error_per_period",
          ">= 0 and < 1", n.error_per_period);
  require(n.delta_factor > 0, "numerics.delta_factor", "> 0", n.delta_factor);
  require(n.lambda_renorm >= 0 && n.lambda_renorm < 1, "numerics.lambda_renorm", ">= 0 and < 1",
          n.lambda_renorm);
  require(n.force_factor > 0, "numerics.force_factor", "> 0", n.force_factor);
  require(n.dt_fixed >= 0, "numerics.dt_fixed", ">= 0", n.dt_fixed);
  require(n.dt_collapse > 0 && n.dt_collapse < 1, "numerics.dt_collapse", "> 0 and < 1",
          n.dt_collapse);
  require(n.reorder_every >= 1, "numerics.reorder_every", ">= 1", n.reorder_every);
  require(n.neighbour_skin >= 0 && n.neighbour_skin <= 1, "numerics.neighbour_skin",
          ">= 0 and <= 1", n.neighbour_skin);

  const auto& m = c.motion;
  if (t.periodic && m.law != MotionLawKind::None) {
    throw InputError("motion.law: must be \"none\" in a periodic box (it has no tank to move), "
                     "got \"" + std::string(enum_to_string(m.law)) + "\"");
  }
  require(m.A >= 0, "motion.A", ">= 0", m.A);
  require(m.f > 0, "motion.f", "> 0", m.f);
  require(m.sigma >= 0, "motion.sigma", ">= 0", m.sigma);
  if (m.law == MotionLawKind::File && m.file.empty()) {
    throw InputError("motion.file: must be non-empty when motion.law is \"file\", got \"\"");
  }
  if (m.law == MotionLawKind::Coupled) {
    require(m.m_s > 0, "motion.m_s", "> 0 for the coupled law", m.m_s);
    require(m.K > 0, "motion.K", "> 0 for the coupled law", m.K);
    require(m.B0 >= 0, "motion.B0", ">= 0 for the coupled law", m.B0);
    require(m.B1 >= 0, "motion.B1", ">= 0 for the coupled law", m.B1);
    require(m.sign_eps > 0, "motion.sign_eps", "> 0 for the coupled law", m.sign_eps);
  }

  require(c.time.periods > 0, "time.periods", "> 0", c.time.periods);
  require(c.time.output_interval > 0 && c.time.output_interval <= c.time.periods,
          "time.output_interval", "> 0 and <= time.periods (" + num(c.time.periods) + ")",
          c.time.output_interval);

  const auto& e = c.ensemble;
  if (e.N_list.empty()) throw InputError("ensemble.N_list: must be non-empty, got []");
  for (std::size_t i = 0; i < e.N_list.size(); ++i) {
    require(e.N_list[i] >= 4 && e.N_list[i] <= 2000, "ensemble.N_list[" + num(i) + "]",
            ">= 4 and <= 2000", e.N_list[i]);
    if (i > 0 && e.N_list[i] <= e.N_list[i - 1]) {
      throw InputError("ensemble.N_list: must be strictly increasing, got " +
                       json(e.N_list).dump());
    }
  }
  require(e.reps >= 1, "ensemble.reps", ">= 1", e.reps);
  require(e.noise >= 0 && e.noise < 0.5, "ensemble.noise", ">= 0 and < 0.5", e.noise);

  require(c.balance.tolerance > 0, "balance.tolerance", "> 0", c.balance.tolerance);
}

std::vector<std::string> builtin_case_names() {
  std::vector<std::string> names;
  for (const auto& b : kBuiltins) names.emplace_back(b.name);
  return names;
}

Case builtin_case(const std::string& name) {
  for (const auto& b : kBuiltins) {
    if (name == b.name) {
      Case c = b.make();
      c.name = b.name;
      return c;
    }
  }
  throw InputError("unknown built-in case '" + name + "' (built-ins: " + builtin_list() + ")");
}

std::optional<std::string> name_in_sets(const std::vector<std::string>& sets) {
  std::optional<std::string> found;
  for (const std::string& s : sets) {
    if (s.rfind("name=", 0) == 0) found = s.substr(5);
  }
  return found;
}

Case load_case(const std::string& name_or_path, const std::optional<std::string>& name_given) {
  namespace fs = std::filesystem;
  if (name_or_path.empty()) {
    throw InputError("case: empty name (built-ins: " + builtin_list() + ")");
  }
  if (is_builtin(name_or_path)) return builtin_case(name_or_path);

  const std::string& path = name_or_path;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw InputError(path + ": no such case file or built-in case (built-ins: " + builtin_list() +
                     ")");
  }
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(path + ": cannot read the case file");

  json j;
  std::string duplicate;  // the first key given twice in one object, as its key path
  try {
    j = json::parse(text.str(), duplicate_key_finder(duplicate));
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw InputError(path + ": malformed JSON: " + parse_message(e.what()));
  } catch (const TooDeep&) {
    throw InputError(path + ": nested deeper than " + std::to_string(kMaxCaseDepth) +
                     " levels (a case file is an object of groups of keys)");
  }
  if (!duplicate.empty()) {
    throw InputError(path + ": " + duplicate +
                     ": given twice in one object (JSON keys must be unique; which one "
                     "applies would depend on the reader)");
  }
  Case c = case_from_json(j, path);
  if ((!j.is_object() || !j.contains("name")) && name_given) {
    try {
      validate_label("name", *name_given, TextKind::Name);
    } catch (const InputError& e) {
      throw InputError("--set name=" + escaped(*name_given, 240) + ": " + e.what());
    }
    c.name = *name_given;
  } else if (!j.is_object() || !j.contains("name")) {
    c.name = fs::path(path).stem().string();
    try {
      validate_label("name", c.name, TextKind::Name);
    } catch (const InputError& e) {
      throw InputError(escaped(path, 240) + ": the case's name is its file name without "
                       "\".json\", which cannot serve: " + e.what() +
                       "; give \"name\" in the file or --set name=...");
    }
  }
  // a recorded motion named by a relative path is the case file's neighbour: resolved against
  // the case file's folder, so that the case runs from any working directory (the built-in
  // bases name no file, so a file here is the case file's)
  if (!c.motion.file.empty() && fs::path(c.motion.file).is_relative()) {
    c.motion.file = (fs::path(path).parent_path() / c.motion.file).lexically_normal().string();
  }
  return c;
}

}  // namespace slosh
