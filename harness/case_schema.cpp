// The case keys' reference (case_schema.hpp) and docs/cases.md generated from it.
#include "case_schema.hpp"

#include <charconv>
#include <nlohmann/json.hpp>
#include <sstream>

#include "case_io.hpp"

namespace slosh {
namespace {

using nlohmann::json;

constexpr SchemaBound gt(double x) { return {x, false}; }
constexpr SchemaBound ge(double x) { return {x, true}; }
constexpr SchemaBound lt(double x) { return {x, false}; }
constexpr SchemaBound le(double x) { return {x, true}; }
constexpr std::nullopt_t any = std::nullopt;

std::string num(double x) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::vector<CaseKeySpec> make_specs() {
  const std::string coupled = "water-coupled";
  const std::string periodic = "taylor-green";
  return {
      // tank
      {"tank.L", "m", any, any,
       ">= 4 dr, one kernel support (dr = H / N; D / N in the periodic box)", {}, "",
       "tank width (x)"},
      {"tank.D", "m", any, any, "> tank.fill_height", {}, "", "tank height (y)"},
      {"tank.W", "m", gt(0), any, "", {}, "",
       "tank depth out of the plane; 3D quantities are the 2D ones (per metre) times W"},
      {"tank.fill_height", "m", ge(0), any, "< tank.D; = tank.D in a periodic box", {}, "",
       "liquid depth H; 0 is a dry tank"},
      {"tank.meniscus_height", "m", ge(0), any,
       "< tank.D - tank.fill_height", {}, "",
       "height of the liquid triangle added at each vertical wall; 0 is a flat surface"},
      {"tank.meniscus_angle_deg", "deg", gt(0), lt(90), "", {}, "",
       "angle of that triangle with the wall"},
      {"tank.periodic", "", any, any, "", {}, "",
       "doubly periodic box of side L x D: no walls, the whole box is fluid"},
      {"tank.vortex_U", "m/s", any, any, "0 unless tank.periodic is true", {}, "",
       "periodic box only: amplitude U of the initial Taylor-Green vortex; 0 is fluid at rest"},
      // fluid
      {"fluid.name", "", any, any, "at most 200 characters, no control characters", {}, "",
       "a label for the reports (\"water\", \"oil\"); not used by the physics"},
      {"fluid.rho0", "kg/m^3", gt(0), le(1e5), "", {}, "",
       "reference density rho0 (the densest liquid, mercury, is 13 534)"},
      {"fluid.mu", "Pa s", ge(0), any, "", {}, "", "dynamic viscosity mu"},
      {"fluid.c0", "m/s", any, any,
       "> 0; >= sqrt(g H / ln 1.1) = 3.24 sqrt(g H): at rest the density at the bottom, "
       "rho0 exp(g H / c0^2), at most 1.1 rho0", {}, "",
       "artificial speed of sound; p = c0^2 (rho - rho0); weakly compressible: c0 >= 10 "
       "sqrt(g H) and 10 U_max (Monaghan 1994)"},
      {"fluid.g", "m/s^2", ge(0), any, "0 in a periodic box", {}, "", "gravity"},
      {"fluid.wall", "", any, any, "", {"free-slip", "no-slip"}, "",
       "wall condition of the viscous term ([model.md](model.md#walls))"},
      // numerics
      {"numerics.N", "-", ge(4), le(2000), "", {}, "",
       "resolution: dr = H / N (D / N in the periodic box); run and ensemble use it, "
       "--N overrides it"},
      {"numerics.support_over_dr", "-", ge(4), le(4), "", {}, "",
       "kernel support 2h in units of dr (Wendland C2, h = 2 dr: 4 is the only value)"},
      {"numerics.C_S", "-", ge(0), any, "", {}, "", "Smagorinsky constant (paper eq. 4)"},
      {"numerics.C_delta", "-", ge(0), any, "", {}, "",
       "density-diffusion constant (paper eq. 3)"},
      {"numerics.viscosity", "", any, any, "", {}, "", "laminar viscous term on"},
      {"numerics.turbulence", "", any, any, "", {}, "", "Smagorinsky turbulent viscosity on"},
      {"numerics.density_diffusion", "", any, any, "", {}, "", "density diffusion D_i on"},
      {"numerics.shifting", "", any, any, "", {}, "", "particle shifting velocity delta u on"},
      {"numerics.shifting_u_div_du", "", any, any, "", {}, "",
       "ALE term -rho0 u_i div(delta u) in the momentum equation on"},
      {"numerics.shift_R", "-", ge(0), any, "", {}, "",
       "anti-clustering coefficient R of delta u*"},
      {"numerics.shift_n", "-", ge(1), any, "", {}, "", "exponent n of delta u*"},
      {"numerics.shift_U", "m/s", ge(0), any, "", {}, "",
       "velocity scale U_max of delta u*; 0 is 2 pi A f of the motion"},
      {"numerics.shift_cap", "-", gt(0), any, "", {}, "",
       "|delta u| is capped at shift_cap x U_max"},
      {"numerics.shift_cap_knee", "-", gt(0), le(1), "", {}, "",
       "fraction of the cap above which |delta u| bends smoothly (C2, tanh) towards it; "
       "1: the hard cap"},
      {"numerics.fs_lambda_surface", "-", gt(0), any, "< numerics.fs_lambda_layer", {}, "",
       "lambda below which a particle is on the free surface (delta u = 0)"},
      {"numerics.fs_lambda_layer", "-", any, le(1), "> numerics.fs_lambda_surface", {}, "",
       "lambda below which a particle is in the surface layer (tangential delta u only)"},
      {"numerics.fs_blend_surface", "-", ge(0), any,
       "(fs_blend_surface + fs_blend_layer) / 2 <= fs_lambda_layer - fs_lambda_surface", {}, "",
       "width in lambda of the smooth (C2) ramp that replaces the free-surface switch of delta u "
       "(delta u = 0 below fs_lambda_surface), centred on it; 0: the sharp class"},
      {"numerics.fs_blend_layer", "-", ge(0), any,
       "(fs_blend_surface + fs_blend_layer) / 2 <= fs_lambda_layer - fs_lambda_surface", {}, "",
       "width in lambda of the smooth (C2) ramp that replaces the layer switch of delta u "
       "(tangential delta u only below fs_lambda_layer), centred on it; 0: the sharp class"},
      {"numerics.shift_relax", "h/c0", any, any,
       "0, or >= numerics.cfl with numerics.integrator ark3, ark4 or ark5", {}, "",
       "IMEX: the shifting velocity relaxes to delta u over tau = shift_relax h / c0 (a state of "
       "its own); 0 is delta u itself ([numerics.md](numerics.md#relaxed-shifting-velocity))"},
      {"numerics.tensile_control", "", any, any, "", {}, "",
       "tensile-instability control of Sun et al. (2018) for interior particles in tension"},
      {"numerics.wall_reflection", "", any, any, "", {}, "",
       "reflect a particle that ends a step less than h beyond a wall"},
      {"numerics.wall_hydrostatic", "", any, any, "", {}, "",
       "hydrostatic correction of the wall-ghost pressure (Adami et al. 2012)"},
      {"numerics.lambda_renorm", "-", ge(0), lt(1), "", {}, "",
       "no renormalisation (L = I) where the smallest eigenvalue of B is below this"},
      {"numerics.integrator", "", any, any, "", {"rk4", "ark3", "ark4", "ark5"}, "",
       "time integration ([numerics.md](numerics.md)); the ark schemes are experimental"},
      {"numerics.implicit_tolerance", "-", ge(1e-14), lt(1), "", {}, "",
       "IMEX: relative residual of each implicit stage solve (below 1e-14 double precision "
       "cannot meet it)"},
      {"numerics.implicit_max_iterations", "-", ge(1), any, "", {}, "",
       "IMEX: GMRES products per stage before the run stops as diverged"},
      {"numerics.implicit_restart", "-", ge(1), le(200), "", {}, "",
       "IMEX: GMRES restart length (Krylov vectors kept)"},
      {"numerics.implicit_shifting", "", any, any, "", {}, "",
       "IMEX: the shifting's continuity terms in the implicit part, with the density diffusion"},
      {"numerics.error_per_period", "dE", ge(0), lt(1), "", {}, "",
       "IMEX step-size control: allowed balance error per period; 0 is no control"},
      {"numerics.cfl", "-", gt(0), le(3), "", {}, "",
       "acoustic limit dt <= cfl h / (c0 + max|u|)"},
      {"numerics.visc_factor", "-", gt(0), any, "", {}, "",
       "viscous limit dt <= visc_factor h^2 / (nu + max nu_T)"},
      {"numerics.delta_factor", "-", gt(0), any, "", {}, "",
       "RK4: density-diffusion limit dt <= delta_factor / max_i sum_j delta_ij F_ij V_j ([numerics.md](numerics.md#time-step-of-rk4)); IMEX: the shortest step of the step-size control ([numerics.md](numerics.md#step-size-control))"},
      {"numerics.force_factor", "-", gt(0), any, "", {}, "",
       "body-force limit dt <= force_factor sqrt(h / max|f|)"},
      {"numerics.dt_fixed", "s", ge(0), any, "", {}, "",
       "a fixed time step when > 0 (integrator tests); 0 is the limits above"},
      {"numerics.dt_collapse", "-", gt(0), lt(1), "", {}, "",
       "the run diverges when dt falls below dt_collapse x the first dt"},
      {"numerics.reorder_every", "steps", ge(1), any, "", {}, "",
       "steps between cell reorderings of the particle arrays"},
      {"numerics.neighbour_skin", "-", ge(0), le(1), "", {}, "",
       "Verlet skin of the neighbour lists, as a fraction of the support 2h: candidates are "
       "searched again when a particle has moved half of it (or the arrays are reordered); "
       "the lists, so the results, are the same bits for any skin; 0 searches at every stage"},
      // motion
      {"motion.law", "", any, any, "", {"damped-cosine", "file", "coupled", "none"}, "",
       "tank motion: forced damped cosine, a recorded file, the coupled 1-DoF rig, or at rest "
       "(\"none\", the only law of a periodic box)"},
      {"motion.A", "m", ge(0), any, "", {}, "",
       "amplitude: y = -A exp(-sigma t) cos(2 pi f t); also sets dE and the default U_max"},
      {"motion.f", "Hz", gt(0), any, "", {}, "",
       "frequency of the damped cosine, and the f0 of T = 1/f0 for every law"},
      {"motion.sigma", "1/s", ge(0), any, "", {}, "", "decay rate of the damped cosine"},
      {"motion.file", "", any, any, "non-empty when motion.law is \"file\"", {}, "",
       "CSV with a header and columns t,y (v,a optional); law = file. A relative path in a "
       "case file is relative to the case file's folder; given with --set, to the working "
       "directory"},
      {"motion.m_s", "kg", gt(0), any, "for the coupled law", {}, coupled,
       "coupled: mass of the tank and its carriage (paper eq. 10)"},
      {"motion.K", "N/m", gt(0), any, "for the coupled law", {}, coupled,
       "coupled: spring stiffness"},
      {"motion.B0", "N", ge(0), any, "for the coupled law", {}, coupled,
       "coupled: Coulomb friction"},
      {"motion.B1", "kg/s", ge(0), any, "for the coupled law", {}, coupled,
       "coupled: viscous friction"},
      {"motion.y0", "m", any, any, "", {}, "", "coupled: initial tank position"},
      {"motion.v0", "m/s", any, any, "", {}, "", "coupled: initial tank velocity"},
      {"motion.sign_eps", "m/s", gt(0), any, "for the coupled law", {}, coupled,
       "coupled: sign(v) is tanh(v / sign_eps) in the Coulomb term"},
      // time
      {"time.periods", "T", any, any, ">= time.output_interval (> 0)", {}, "",
       "simulated time; --periods overrides it"},
      {"time.output_interval", "T", gt(0), any, "<= time.periods", {}, "",
       "interval of the series rows (run.json, series.csv)"},
      // ensemble
      {"ensemble.N_list", "-", ge(4), le(2000), "strictly increasing, non-empty", {}, "",
       "resolutions of convergence (each entry); --N overrides it"},
      {"ensemble.reps", "-", ge(1), any, "", {}, "",
       "members per ensemble; --reps overrides it"},
      {"ensemble.noise", "dr", ge(0), lt(0.5), "", {}, "",
       "amplitude of the uniform noise on the initial lattice positions"},
      {"ensemble.seed", "", any, any, "", {}, "",
       "base seed (unsigned 64-bit); member k runs with SplitMix64(seed, k); --seed overrides it"},
      // balance
      {"balance.tolerance", "dE", gt(0), any, "", {}, "",
       "the run fails (exit 3) when |R| / dE exceeds this after any step"},
  };
}

/// Text in a code span; nothing for no text. (Appending: GCC 12 gives a false -Wrestrict
/// for "literal" + std::string&&.)
std::string cell(const std::string& s) {
  if (s.empty()) return "";
  std::string out = "`";
  out += s;
  out += '`';
  return out;
}

/// Text for a table cell: a '|' would end the cell, so it is escaped.
std::string table_text(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

/// A value in a table cell: its JSON text in a code span.
std::string value_cell(const json& v) { return cell(v.dump()); }

/// The allowed values of a key: its range, or for an unbounded key what its type admits.
std::string allowed_cell(const CaseKeySpec& s, const json& value) {
  const std::string range = case_key_range(s);
  if (range != "any") return cell(range);
  if (value.is_boolean()) return cell("true, false");
  if (value.is_number_unsigned()) return cell("0 to 2^64 - 1");
  if (value.is_string()) return "any string";
  return "any";
}

const json& at_path(const json& j, const std::string& path) {
  const auto dot = path.find('.');
  return j.at(path.substr(0, dot)).at(path.substr(dot + 1));
}

}  // namespace

const std::vector<CaseKeySpec>& case_key_specs() {
  static const std::vector<CaseKeySpec> specs = make_specs();
  return specs;
}

std::string case_key_range(const CaseKeySpec& s) {
  std::string r;
  if (!s.choices.empty()) {
    for (const std::string& c : s.choices) r += (r.empty() ? "" : ", ") + std::string("\"") + c + "\"";
    return r;
  }
  if (s.lo && s.hi && s.lo->value == s.hi->value) {
    r = num(s.lo->value);
  } else {
    if (s.lo) r = (s.lo->inclusive ? ">= " : "> ") + num(s.lo->value);
    if (s.hi) r += (r.empty() ? "" : " and ") + std::string(s.hi->inclusive ? "<= " : "< ") + num(s.hi->value);
  }
  if (!s.condition.empty()) r += (r.empty() ? "" : "; ") + s.condition;
  return r.empty() ? "any" : r;
}

std::string case_schema_markdown() {
  const json base = case_to_json(builtin_case("water-forced"));
  std::ostringstream md;
  md << "# Case keys\n\n"
        "This page lists every key of a case file: its default (that of the built-in case "
        "`water-forced`), its unit, the range `slosh-study` accepts and what it means; then, for "
        "each built-in case, the keys in which it differs from `water-forced`. It is generated: "
        "`slosh-study show --schema > docs/cases.md` writes it, and the test `docs.Cases` fails "
        "when the two differ. How the keys enter the model is in [model.md](model.md), the time "
        "step in [numerics.md](numerics.md).\n\n"
        "A case file is a JSON object with the groups below; every key is optional, unknown keys "
        "are an error. `\"base\": \"oil-forced\"` starts from another built-in case, and "
        "`\"schema\": \"slosh-study.case/1\"` may be given. `\"name\"` (default: the case "
        "file's name without `.json`, or the built-in case's) labels the reports and names the "
        "default output folder `out/COMMAND-NAME`: non-empty UTF-8, at most 200 characters, no `/`, "
        "`\\` or control characters (nor the bidirectional overrides); a file name that cannot "
        "serve needs a `\"name\"` in the file. A `--set` value may be a JSON object for a whole "
        "group (`--set 'fluid={\"mu\": 0.01, \"c0\": 20}'` sets the keys it names), read as "
        "strictly as a case file. `slosh-study show CASE` prints a case "
        "with every key resolved, and `--set group.key=value` (repeatable, applied in order) "
        "changes one key on the command line. Every number must be finite. Units: SI; `T` is the "
        "period 1/`motion.f`, `dr` the particle spacing, `dE` the energy scale "
        "rho0 L H g 2A (J/m), `-` dimensionless.\n";
  std::string group;
  for (const CaseKeySpec& s : case_key_specs()) {
    const std::string g = s.path.substr(0, s.path.find('.'));
    if (g != group) {
      group = g;
      md << "\n## " << group << "\n\n"
         << "| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n";
    }
    md << "| " << cell(s.path) << " | " << value_cell(at_path(base, s.path)) << " | "
       << cell(s.unit) << " | " << allowed_cell(s, at_path(base, s.path)) << " | " << table_text(s.meaning)
       << " |\n";
  }
  md << "\n## Built-in cases\n\n"
        "`slosh-study cases` lists them; each is `water-forced` with these keys changed.\n\n"
        "| case | keys that differ from `water-forced` |\n|---|---|\n";
  for (const std::string& name : builtin_case_names()) {
    const json c = case_to_json(builtin_case(name));
    std::string diff;
    for (const CaseKeySpec& s : case_key_specs()) {
      const json& v = at_path(c, s.path);
      if (v != at_path(base, s.path))
        diff += (diff.empty() ? "" : ", ") + cell(s.path) + " " + value_cell(v);
    }
    md << "| `" << name << "` | " << (diff.empty() ? "(the defaults above)" : diff) << " |\n";
  }
  return md.str();
}

}  // namespace slosh
