// Tests of harness/case_io.cpp: JSON <-> Case, --set, validation messages, built-in cases
// and the checked-in case files under studies/cases/.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>

#include "case_io.hpp"
#include "errors.hpp"

namespace slosh {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

#ifndef SLOSH_SOURCE_DIR
#error "SLOSH_SOURCE_DIR must be defined (the repository root)"
#endif

/// Two cases are equal when their fully resolved JSON is.
void expect_same_case(const Case& a, const Case& b) { EXPECT_EQ(case_to_json(a), case_to_json(b)); }

/// Runs fn, which must throw InputError whose message contains every one of `parts`.
void expect_input_error(const std::function<void()>& fn, std::initializer_list<std::string> parts) {
  try {
    fn();
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message not one line: " << what;
    for (const auto& p : parts) {
      EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    }
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return;
  }
  ADD_FAILURE() << "expected InputError, nothing thrown";
}

/// case_from_json on a JSON text, the source named "test.json".
Case from_text(const std::string& text) { return case_from_json(json::parse(text), "test.json"); }

/// A scratch directory, removed at the end of the test.
class CaseFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("slosh_test_case_io_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& file_name, const std::string& text) {
    fs::path p = dir_ / file_name;
    std::ofstream(p) << text;
    return p.string();
  }

  fs::path dir_;
};

// ---- built-in cases -------------------------------------------------------------------------

TEST(BuiltinCases, NamesInOrder) {
  std::vector<std::string> expected{"water-forced", "oil-forced",  "water-coupled",
                                    "oil-coupled",  "hydrostatic", "taylor-green"};
  EXPECT_EQ(builtin_case_names(), expected);
}

TEST(BuiltinCases, EveryBuiltinValidatesAndKeepsItsName) {
  for (const auto& name : builtin_case_names()) {
    SCOPED_TRACE(name);
    Case c = builtin_case(name);
    EXPECT_EQ(c.name, name);
    EXPECT_NO_THROW(validate_case(c));
  }
}

TEST(BuiltinCases, WaterForcedIsTheStructDefaults) {
  Case defaults;
  expect_same_case(builtin_case("water-forced"), defaults);
}

TEST(BuiltinCases, OilAndCoupledVariants) {
  Case oil = builtin_case("oil-forced");
  EXPECT_EQ(oil.fluid.name, "oil");
  EXPECT_EQ(oil.fluid.rho0, 900);
  EXPECT_EQ(oil.fluid.mu, 4.5e-2);
  EXPECT_EQ(oil.fluid.wall, WallCondition::NoSlip);
  EXPECT_EQ(oil.motion.law, MotionLawKind::DampedCosine);

  Case wc = builtin_case("water-coupled");
  EXPECT_EQ(wc.fluid.name, "water");
  EXPECT_EQ(wc.fluid.wall, WallCondition::FreeSlip);
  EXPECT_EQ(wc.motion.law, MotionLawKind::Coupled);

  Case oc = builtin_case("oil-coupled");
  EXPECT_EQ(oc.fluid.rho0, 900);
  EXPECT_EQ(oc.fluid.wall, WallCondition::NoSlip);
  EXPECT_EQ(oc.motion.law, MotionLawKind::Coupled);
}

TEST(BuiltinCases, VerificationCases) {
  Case h = builtin_case("hydrostatic");
  EXPECT_EQ(h.motion.law, MotionLawKind::None);
  EXPECT_EQ(h.numerics.N, 20);
  EXPECT_FALSE(h.numerics.shifting);
  EXPECT_TRUE(h.numerics.viscosity);
  EXPECT_TRUE(h.numerics.density_diffusion);
  EXPECT_DOUBLE_EQ(h.time.periods / h.motion.f, 1.0);

  Case tg = builtin_case("taylor-green");
  EXPECT_TRUE(tg.tank.periodic);
  EXPECT_EQ(tg.tank.L, 1);
  EXPECT_EQ(tg.tank.D, 1);
  EXPECT_EQ(tg.tank.fill_height, tg.tank.D);
  EXPECT_EQ(tg.fluid.g, 0);
  EXPECT_EQ(tg.fluid.rho0, 1);
  EXPECT_EQ(tg.fluid.mu, 0.01);
  EXPECT_EQ(tg.fluid.c0, 10);
  EXPECT_EQ(tg.motion.law, MotionLawKind::None);
  EXPECT_EQ(tg.numerics.N, 50);
  EXPECT_FALSE(tg.numerics.turbulence);
  EXPECT_TRUE(tg.numerics.density_diffusion);
  EXPECT_TRUE(tg.numerics.shifting);
  EXPECT_DOUBLE_EQ(tg.time.periods / tg.motion.f, 1.0);  // t_end = 1 s
}

TEST(BuiltinCases, UnknownNameThrows) {
  expect_input_error([] { builtin_case("water"); }, {"water", "water-forced"});
}

// ---- JSON layout and round trip -------------------------------------------------------------

TEST(CaseJson, LayoutAndEnumsAsStrings) {
  json j = case_to_json(builtin_case("oil-coupled"));
  EXPECT_EQ(j.at("schema"), "slosh-study.case/1");
  EXPECT_EQ(j.at("name"), "oil-coupled");
  EXPECT_FALSE(j.contains("base"));
  for (const char* g : {"tank", "fluid", "numerics", "motion", "time", "ensemble", "balance"}) {
    EXPECT_TRUE(j.at(g).is_object()) << g;
  }
  EXPECT_EQ(j.size(), 9u);
  EXPECT_EQ(j["fluid"]["wall"], "no-slip");
  EXPECT_EQ(j["motion"]["law"], "coupled");
  EXPECT_TRUE(j["numerics"]["N"].is_number_integer());
  EXPECT_TRUE(j["ensemble"]["seed"].is_number_unsigned());
  EXPECT_EQ(j["ensemble"]["N_list"], json::parse("[50,100,200]"));
  EXPECT_EQ(j["tank"]["meniscus_angle_deg"], 45.0);
  EXPECT_EQ(j["numerics"]["shifting_u_div_du"], true);
  EXPECT_EQ(j["motion"]["file"], "");
  // Every field of case.hpp is written: count them per group.
  EXPECT_EQ(j["tank"].size(), 8u);
  EXPECT_EQ(j["fluid"].size(), 6u);
  EXPECT_EQ(j["numerics"].size(), 37u);
  EXPECT_EQ(j["motion"].size(), 12u);
  EXPECT_EQ(j["time"].size(), 2u);
  EXPECT_EQ(j["ensemble"].size(), 4u);
  EXPECT_EQ(j["balance"].size(), 1u);

  EXPECT_EQ(case_to_json(builtin_case("water-forced"))["fluid"]["wall"], "free-slip");
  EXPECT_EQ(case_to_json(builtin_case("water-forced"))["motion"]["law"], "damped-cosine");
  EXPECT_EQ(case_to_json(builtin_case("hydrostatic"))["motion"]["law"], "none");
}

TEST(CaseJson, RoundTripEveryBuiltin) {
  for (const auto& name : builtin_case_names()) {
    SCOPED_TRACE(name);
    Case c = builtin_case(name);
    json j = case_to_json(c);
    Case back = case_from_json(j, name);
    expect_same_case(back, c);
    // Also through text, as the files are written.
    Case back_text = case_from_json(json::parse(j.dump(2)), name);
    expect_same_case(back_text, c);
    EXPECT_EQ(back.name, name);
    EXPECT_EQ(back.motion.law, c.motion.law);
    EXPECT_EQ(back.fluid.wall, c.fluid.wall);
    EXPECT_EQ(back.ensemble.N_list, c.ensemble.N_list);
  }
}

TEST(CaseJson, RoundTripOfNonDefaultValues) {
  Case c = builtin_case("water-forced");
  c.motion.law = MotionLawKind::File;
  c.motion.file = "/tmp/motion.csv";
  c.ensemble.seed = 18446744073709551615ull;
  c.ensemble.N_list = {10, 20};
  c.numerics.dt_fixed = 1.0 / 3.0;
  Case back = case_from_json(case_to_json(c), "x");
  EXPECT_EQ(back.motion.law, MotionLawKind::File);
  EXPECT_EQ(back.motion.file, "/tmp/motion.csv");
  EXPECT_EQ(back.ensemble.seed, 18446744073709551615ull);
  EXPECT_EQ(back.numerics.dt_fixed, 1.0 / 3.0);
  expect_same_case(back, c);
}

TEST(CaseJson, PartialFileResolvesWithDefaults) {
  Case c = from_text(R"({"numerics":{"N":20}})");
  Case expected = builtin_case("water-forced");
  expected.numerics.N = 20;
  expect_same_case(c, expected);
}

TEST(CaseJson, BaseSelectsTheDefaults) {
  Case c = from_text(R"({"base":"oil-coupled","numerics":{"N":30},"name":"mine"})");
  Case expected = builtin_case("oil-coupled");
  expected.numerics.N = 30;
  expected.name = "mine";
  expect_same_case(c, expected);
  // Without a name the base's name is kept.
  EXPECT_EQ(from_text(R"({"base":"oil-forced"})").name, "oil-forced");
}

TEST(CaseJson, IntegralDoublesAcceptedForIntegers) {
  Case c = from_text(R"({"numerics":{"N":20.0},"ensemble":{"N_list":[25.0,50],"seed":7.0}})");
  EXPECT_EQ(c.numerics.N, 20);
  EXPECT_EQ(c.ensemble.N_list, (std::vector<int>{25, 50}));
  EXPECT_EQ(c.ensemble.seed, 7u);
  // And integers for doubles.
  EXPECT_EQ(from_text(R"({"tank":{"L":1}})").tank.L, 1.0);
}

TEST(CaseJson, SchemaAcceptedWhenRight) {
  EXPECT_NO_THROW(from_text(R"({"schema":"slosh-study.case/1"})"));
}

// ---- validation errors name the key path ----------------------------------------------------

TEST(CaseErrors, UnknownTopLevelKey) {
  expect_input_error([] { from_text(R"({"tnak":{}})"); }, {"test.json", "unknown key 'tnak'"});
}

TEST(CaseErrors, UnknownNestedKey) {
  expect_input_error([] { from_text(R"({"numerics":{"foo":1}})"); },
                     {"test.json: unknown key 'numerics.foo'"});
}

TEST(CaseErrors, WrongType) {
  expect_input_error([] { from_text(R"({"numerics":{"N":"20"}})"); },
                     {"test.json: numerics.N: expected integer, got string"});
  expect_input_error([] { from_text(R"({"tank":{"L":true}})"); },
                     {"tank.L", "expected number, got boolean"});
  expect_input_error([] { from_text(R"({"numerics":{"shifting":1}})"); },
                     {"numerics.shifting", "expected boolean"});
  expect_input_error([] { from_text(R"({"fluid":{"name":5}})"); }, {"fluid.name", "string"});
  expect_input_error([] { from_text(R"({"numerics":5})"); }, {"numerics", "expected object"});
  expect_input_error([] { from_text(R"([1,2])"); }, {"test.json", "object"});
}

TEST(CaseErrors, NonIntegralNumberForInteger) {
  expect_input_error([] { from_text(R"({"numerics":{"N":20.5}})"); },
                     {"numerics.N", "expected integer, got 20.5"});
  expect_input_error([] { from_text(R"({"numerics":{"N":1e12}})"); }, {"numerics.N"});
}

TEST(CaseErrors, ResolutionOutOfRange) {
  expect_input_error([] { from_text(R"({"numerics":{"N":0}})"); },
                     {"test.json: numerics.N: must be >= 4", "got 0"});
  expect_input_error([] { from_text(R"({"numerics":{"N":-5}})"); }, {"numerics.N", "got -5"});
  expect_input_error([] { from_text(R"({"numerics":{"N":2001}})"); }, {"numerics.N", "2000"});
}

TEST(CaseErrors, RepsZero) {
  expect_input_error([] { from_text(R"({"ensemble":{"reps":0}})"); },
                     {"ensemble.reps: must be >= 1, got 0"});
}

TEST(CaseErrors, FreeSurfaceThresholdsReversed) {
  expect_input_error(
      [] { from_text(R"({"numerics":{"fs_lambda_surface":0.8,"fs_lambda_layer":0.4}})"); },
      {"numerics.fs_lambda_surface", "fs_lambda_layer"});
  expect_input_error([] { from_text(R"({"numerics":{"fs_lambda_layer":1.5}})"); },
                     {"numerics.fs_lambda_layer"});
}

TEST(CaseErrors, FillNotBelowTankHeight) {
  expect_input_error([] { from_text(R"({"tank":{"fill_height":0.06}})"); },
                     {"tank.fill_height", "< tank.D", "got 0.06"});
  expect_input_error([] { from_text(R"({"tank":{"fill_height":-0.01}})"); }, {"tank.fill_height"});
  // Periodic: the whole box is fluid.
  expect_input_error([] { from_text(R"({"base":"taylor-green","tank":{"fill_height":0.5}})"); },
                     {"tank.fill_height", "periodic"});
}

TEST(CaseErrors, UnknownEnumString) {
  expect_input_error([] { from_text(R"({"fluid":{"wall":"slip"}})"); },
                     {"fluid.wall", "\"free-slip\"", "\"no-slip\"", "got \"slip\""});
  expect_input_error([] { from_text(R"({"motion":{"law":"sine"}})"); },
                     {"motion.law", "damped-cosine", "none"});
  expect_input_error([] { from_text(R"({"motion":{"law":2}})"); }, {"motion.law"});
}

TEST(CaseErrors, NListNotIncreasing) {
  expect_input_error([] { from_text(R"({"ensemble":{"N_list":[50,50,100]}})"); },
                     {"ensemble.N_list", "strictly increasing"});
  expect_input_error([] { from_text(R"({"ensemble":{"N_list":[]}})"); },
                     {"ensemble.N_list", "non-empty"});
  expect_input_error([] { from_text(R"({"ensemble":{"N_list":[2,50]}})"); },
                     {"ensemble.N_list[0]"});
  expect_input_error([] { from_text(R"({"ensemble":{"N_list":[50,"x"]}})"); },
                     {"ensemble.N_list[1]", "expected integer"});
}

TEST(CaseErrors, BaseUnknown) {
  expect_input_error([] { from_text(R"({"base":"water"})"); },
                     {"test.json: base", "unknown built-in case 'water'"});
  expect_input_error([] { from_text(R"({"base":3})"); }, {"base"});
}

TEST(CaseErrors, WrongSchema) {
  expect_input_error([] { from_text(R"({"schema":"slosh-study.case/2"})"); }, {"schema"});
}

TEST(CaseErrors, OtherRanges) {
  expect_input_error([] { from_text(R"({"numerics":{"support_over_dr":3}})"); },
                     {"numerics.support_over_dr", "Wendland C2"});
  expect_input_error([] { from_text(R"({"numerics":{"cfl":3.5}})"); }, {"numerics.cfl"});
  expect_input_error([] { from_text(R"({"numerics":{"dt_collapse":1}})"); },
                     {"numerics.dt_collapse"});
  expect_input_error([] { from_text(R"({"numerics":{"integrator":"rk5"}})"); },
                     {"numerics.integrator", "ark4"});
  expect_input_error([] { from_text(R"({"numerics":{"implicit_tolerance":0}})"); },
                     {"numerics.implicit_tolerance"});
  expect_input_error([] { from_text(R"({"numerics":{"implicit_max_iterations":0}})"); },
                     {"numerics.implicit_max_iterations"});
  expect_input_error([] { from_text(R"({"numerics":{"implicit_restart":0}})"); },
                     {"numerics.implicit_restart"});
  expect_input_error([] { from_text(R"({"numerics":{"error_per_period":-1e-4}})"); },
                     {"numerics.error_per_period"});
  expect_input_error([] { from_text(R"({"numerics":{"neighbour_skin":-0.1}})"); },
                     {"numerics.neighbour_skin", ">= 0"});
  expect_input_error([] { from_text(R"({"numerics":{"neighbour_skin":1.5}})"); },
                     {"numerics.neighbour_skin"});
  expect_input_error([] { from_text(R"({"numerics":{"shift_cap_knee":0}})"); },
                     {"numerics.shift_cap_knee", "> 0 and <= 1"});
  expect_input_error([] { from_text(R"({"numerics":{"shift_cap_knee":1.5}})"); },
                     {"numerics.shift_cap_knee", "> 0 and <= 1"});
  expect_input_error([] { from_text(R"({"numerics":{"fs_blend_surface":-0.1}})"); },
                     {"numerics.fs_blend_surface", ">= 0"});
  expect_input_error([] { from_text(R"({"numerics":{"fs_blend_layer":-0.1}})"); },
                     {"numerics.fs_blend_layer", ">= 0"});
  expect_input_error(
      [] { from_text(R"({"numerics":{"fs_blend_surface":0.3,"fs_blend_layer":0.41}})"); },
      {"numerics.fs_blend_layer", "overlap"});
  expect_input_error([] { from_text(R"({"numerics":{"fs_blend_surface":0.8}})"); },
                     {"numerics.fs_blend_surface", "layer threshold"});
  expect_input_error([] { from_text(R"({"numerics":{"fs_blend_layer":"wide"}})"); },
                     {"numerics.fs_blend_layer"});
  expect_input_error(
      [] { from_text(R"({"numerics":{"integrator":"ark4","shift_relax":-1}})"); },
      {"numerics.shift_relax", ">= numerics.cfl"});
  expect_input_error(
      [] { from_text(R"({"numerics":{"integrator":"ark4","shift_relax":1}})"); },
      {"numerics.shift_relax", ">= numerics.cfl (1.5)"});
  // the relaxed shifting velocity is a state of the IMEX integrators only
  expect_input_error([] { from_text(R"({"numerics":{"shift_relax":3}})"); },
                     {"numerics.shift_relax", "rk4"});
  EXPECT_NO_THROW(from_text(R"({"numerics":{"integrator":"ark4","shift_relax":3}})"));
  expect_input_error([] { from_text(R"({"numerics":{"fs_blend":0.1}})"); },
                     {"numerics.fs_blend"});  // the key of the single width is gone
  expect_input_error([] { from_text(R"({"tank":{"meniscus_angle_deg":90}})"); },
                     {"tank.meniscus_angle_deg"});
  expect_input_error([] { from_text(R"({"tank":{"vortex_U":1}})"); },
                     {"tank.vortex_U", "periodic"});
  expect_input_error([] { from_text(R"({"fluid":{"rho0":0}})"); }, {"fluid.rho0"});
  expect_input_error([] { from_text(R"({"fluid":{"mu":-1}})"); }, {"fluid.mu"});
  expect_input_error([] { from_text(R"({"motion":{"f":0}})"); }, {"motion.f"});
  expect_input_error([] { from_text(R"({"time":{"periods":2,"output_interval":3}})"); },
                     {"time.output_interval"});
  expect_input_error([] { from_text(R"({"ensemble":{"noise":0.5}})"); }, {"ensemble.noise"});
  expect_input_error([] { from_text(R"({"ensemble":{"seed":-1}})"); },
                     {"ensemble.seed", "unsigned"});
  expect_input_error([] { from_text(R"({"balance":{"tolerance":0}})"); }, {"balance.tolerance"});
  Case inf_case;
  inf_case.tank.W = std::numeric_limits<double>::infinity();
  expect_input_error([&] { validate_case(inf_case); }, {"tank.W: must be finite, got inf"});
  expect_input_error([] { from_text(R"({"name":""})"); }, {"name"});
}

TEST(CaseErrors, MotionLawRequirements) {
  expect_input_error([] { from_text(R"({"motion":{"law":"file"}})"); }, {"motion.file"});
  EXPECT_NO_THROW(from_text(R"({"motion":{"law":"file","file":"m.csv"}})"));
  expect_input_error([] { from_text(R"({"motion":{"law":"coupled","m_s":0}})"); }, {"motion.m_s"});
  expect_input_error([] { from_text(R"({"motion":{"law":"coupled","sign_eps":0}})"); },
                     {"motion.sign_eps"});
  // The coupled parameters are not checked for another law.
  EXPECT_NO_THROW(from_text(R"({"motion":{"m_s":0}})"));
}

TEST(CaseErrors, ValidateCaseDirectly) {
  Case c;
  c.numerics.N = 3;
  expect_input_error([&] { validate_case(c); }, {"numerics.N: must be >= 4 and <= 2000, got 3"});
}

// ---- --set ----------------------------------------------------------------------------------

TEST(ApplySet, IntegersDoublesBooleansStringsLists) {
  Case c = builtin_case("water-forced");
  apply_set(c, "numerics.N=20");
  EXPECT_EQ(c.numerics.N, 20);
  apply_set(c, "numerics.N=30.0");
  EXPECT_EQ(c.numerics.N, 30);
  apply_set(c, "fluid.mu=2.5e-3");
  EXPECT_EQ(c.fluid.mu, 2.5e-3);
  apply_set(c, "tank.L=1");
  EXPECT_EQ(c.tank.L, 1.0);
  apply_set(c, "numerics.turbulence=false");
  EXPECT_FALSE(c.numerics.turbulence);
  apply_set(c, "fluid.wall=no-slip");  // not JSON: taken as a string
  EXPECT_EQ(c.fluid.wall, WallCondition::NoSlip);
  apply_set(c, "fluid.wall=\"free-slip\"");  // JSON string
  EXPECT_EQ(c.fluid.wall, WallCondition::FreeSlip);
  apply_set(c, "motion.file=/tmp/x.csv");
  apply_set(c, "motion.law=file");
  EXPECT_EQ(c.motion.law, MotionLawKind::File);
  EXPECT_EQ(c.motion.file, "/tmp/x.csv");
  apply_set(c, "motion.law=none");
  EXPECT_EQ(c.motion.law, MotionLawKind::None);
  apply_set(c, "ensemble.N_list=[25,50,100]");
  EXPECT_EQ(c.ensemble.N_list, (std::vector<int>{25, 50, 100}));
  apply_set(c, "ensemble.seed=12345678901234");
  EXPECT_EQ(c.ensemble.seed, 12345678901234u);
  apply_set(c, "name=my-run");
  EXPECT_EQ(c.name, "my-run");
  apply_set(c, "fluid.name=2024");  // string fields take the text verbatim
  EXPECT_EQ(c.fluid.name, "2024");
  apply_set(c, R"(numerics={"C_S":0.1,"shift_n":3})");  // a whole group
  EXPECT_EQ(c.numerics.C_S, 0.1);
  EXPECT_EQ(c.numerics.shift_n, 3);
}

TEST(ApplySet, ValueMayContainEquals) {
  Case c;
  apply_set(c, "motion.file=/tmp/a=b.csv");
  EXPECT_EQ(c.motion.file, "/tmp/a=b.csv");
}

TEST(ApplySet, BadSyntax) {
  Case c;
  expect_input_error([&] { apply_set(c, "numerics.N"); }, {"--set numerics.N", "key.path=value"});
  expect_input_error([&] { apply_set(c, "=20"); }, {"--set =20", "empty key"});
}

TEST(ApplySet, UnknownKey) {
  Case c;
  expect_input_error([&] { apply_set(c, "numerics.foo=1"); },
                     {"--set numerics.foo", "unknown key 'numerics.foo'"});
  expect_input_error([&] { apply_set(c, "foo=1"); }, {"unknown key 'foo'"});
  expect_input_error([&] { apply_set(c, "numerics.N.x=1"); }, {"unknown key 'numerics.N.x'"});
  expect_input_error([&] { apply_set(c, "base=oil-forced"); }, {"--set base"});
}

TEST(ApplySet, WrongType) {
  Case c;
  expect_input_error([&] { apply_set(c, "numerics.N=abc"); },
                     {"--set numerics.N: expected integer, got string"});
  expect_input_error([&] { apply_set(c, "numerics.shifting=1"); },
                     {"--set numerics.shifting", "expected boolean"});
  expect_input_error([&] { apply_set(c, "ensemble.N_list=50"); },
                     {"--set ensemble.N_list", "array"});
  expect_input_error([&] { apply_set(c, "fluid.wall=slip"); }, {"--set fluid.wall", "slip"});
  expect_input_error([&] { apply_set(c, "tank.L=1e999"); },
                     {"--set tank.L", "number out of range of a double"});
}

TEST(ApplySet, OutOfRangeIsValidatedAndLeavesCaseUnchanged) {
  Case c;
  expect_input_error([&] { apply_set(c, "numerics.N=0"); },
                     {"--set numerics.N=0", "numerics.N: must be >= 4"});
  expect_input_error([&] { apply_set(c, "ensemble.N_list=[100,50]"); },
                     {"ensemble.N_list", "strictly increasing"});
  expect_input_error([&] { apply_set(c, "motion.law=file"); }, {"motion.file"});
  expect_same_case(c, Case{});
}

// ---- load_case and the checked-in case files ------------------------------------------------

TEST_F(CaseFileTest, BuiltinNameResolves) {
  expect_same_case(load_case("oil-forced"), builtin_case("oil-forced"));
}

TEST_F(CaseFileTest, FileWithOnlyNResolvesWithDefaults) {
  std::string path = write("my_case.json", R"({"numerics":{"N":20}})");
  Case c = load_case(path);
  Case expected = builtin_case("water-forced");
  expected.numerics.N = 20;
  expected.name = "my_case";  // the file stem
  expect_same_case(c, expected);
}

TEST_F(CaseFileTest, NameKeyOverridesStem) {
  std::string path = write("x.json", R"({"name":"named","base":"oil-forced"})");
  Case c = load_case(path);
  EXPECT_EQ(c.name, "named");
  EXPECT_EQ(c.fluid.name, "oil");
}

TEST_F(CaseFileTest, MalformedJson) {
  std::string path = write("bad.json", "{\"numerics\": {\"N\": 20,}\n}\n");
  expect_input_error([&] { load_case(path); }, {path + ": malformed JSON: ", "line 1"});
  std::string overflow = write("overflow.json", R"({"tank":{"L":1e999}})");
  expect_input_error([&] { load_case(overflow); }, {overflow + ": malformed JSON", "1e999"});
  std::string empty = write("empty.json", "");
  expect_input_error([&] { load_case(empty); }, {empty + ": malformed JSON"});
}

TEST_F(CaseFileTest, MissingFile) {
  std::string path = (dir_ / "nope.json").string();
  expect_input_error([&] { load_case(path); }, {path + ": no such case file or built-in case",
                                                "water-forced", "taylor-green"});
  expect_input_error([&] { load_case("water-forcd"); }, {"water-forcd", "built-ins"});
}

TEST_F(CaseFileTest, ValidationErrorNamesTheFile) {
  std::string path = write("v.json", R"({"ensemble":{"reps":0}})");
  expect_input_error([&] { load_case(path); }, {path + ": ensemble.reps: must be >= 1"});
  std::string unknown = write("u.json", R"({"numerics":{"foo":1}})");
  expect_input_error([&] { load_case(unknown); }, {unknown + ": unknown key 'numerics.foo'"});
}

TEST_F(CaseFileTest, ShownCaseLoadsBack) {
  // What `slosh-study show` prints can be saved and run again unchanged.
  for (const auto& name : builtin_case_names()) {
    std::string path = write(name + "_copy.json", case_to_json(builtin_case(name)).dump(2));
    expect_same_case(load_case(path), builtin_case(name));
  }
}

TEST(StudiesCaseFiles, EqualTheBuiltins) {
  const fs::path dir = fs::path(SLOSH_SOURCE_DIR) / "studies" / "cases";
  for (const char* name : {"water-forced", "oil-forced", "water-coupled", "oil-coupled"}) {
    SCOPED_TRACE(name);
    fs::path path = dir / (std::string(name) + ".json");
    ASSERT_TRUE(fs::is_regular_file(path)) << path;
    std::ifstream in(path);
    json file = json::parse(in);
    EXPECT_EQ(file, case_to_json(builtin_case(name)))
        << "regenerate " << path << " from `slosh-study show " << name << "`";
    expect_same_case(load_case(path.string()), builtin_case(name));
  }
}

// Text echoed in a one-line message: control characters escaped, long text cut at a character
// boundary with the count of what was left out.
TEST(Escaped, KeepsAMessageOnOneLine) {
  EXPECT_EQ(escaped("a\nb\tc\x1b[31m\x7f"), "a\\nb\\tc\\x1b[31m\\x7f");
  EXPECT_EQ(escaped("plain \xc3\xbc"), "plain \xc3\xbc");  // UTF-8 passes
  EXPECT_EQ(escaped(std::string(10, 'x'), 4), "xxxx ... (6 more bytes)");
  // "ab" + u-umlaut (2 bytes): a cut after 3 bytes would split the character
  EXPECT_EQ(escaped("ab\xc3\xbc", 3), "ab ... (2 more bytes)");
  // nor an escape: \x01 takes 4 bytes
  EXPECT_EQ(escaped("\x01" + std::string(5, '\x80'), 5), "\\x01\x80 ... (4 more bytes)");
}

// The case's name and fluid.name: characters, not bytes, are counted; C1 controls, the
// bidirectional overrides and invalid UTF-8 are refused, and the message shows them escaped.
TEST(CaseLabels, CountCharactersAndRefuseInvisibleControls) {
  Case c = builtin_case("water-forced");
  std::string u150;
  for (int i = 0; i < 150; ++i) u150 += "\xc3\xbc";  // 150 characters, 300 bytes
  c.name = u150;
  EXPECT_NO_THROW(validate_case(c));
  c.name = u150 + std::string(51, 'x');
  expect_input_error([&] { validate_case(c); }, {"name: at most 200 characters", "got 201"});
  // C1 NEL, RLO, a stray byte, ESC, an overlong '/', a surrogate, past U+10FFFF, U+2028
  for (const std::string bad : {"a\xc2\x85" "b", "a\xe2\x80\xae" "b", "a\xff" "b", "a\x1b[1m",
                                "a\xc0\xaf" "b", "a\xed\xa0\x80" "b", "a\xf4\x90\x80\x80" "b",
                                "a\xe2\x80\xa8" "b"}) {
    c.name = bad;
    try {
      validate_case(c);
      ADD_FAILURE() << "accepted " << escaped(bad);
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("name: ", 0), 0u) << what;
      EXPECT_EQ(what.find('\x1b'), std::string::npos) << escaped(what);
    }
  }
  c = builtin_case("water-forced");
  c.fluid.name = std::string(201, 'w');
  expect_input_error([&] { validate_case(c); }, {"fluid.name: at most 200 characters"});
}

}  // namespace
}  // namespace slosh
