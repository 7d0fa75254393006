// The slosh-study command line (INTERFACE.md): bad input exits 2 with a message naming
// the culprit and writes nothing; cases/show/--version; a short run writes complete,
// reproducible reports; ensembles resume; an MPI ensemble equals the serial one.
// All simulations are the hydrostatic case at N = 8 for 0.1-0.2 periods (well under a
// second each).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "atomic_file.hpp"

#ifndef SLOSH_STUDY_EXE
#error "SLOSH_STUDY_EXE must be defined (path of the slosh-study executable)"
#endif
#ifndef SLOSH_SOURCE_DIR
#error "SLOSH_SOURCE_DIR must be defined (the source tree holding studies/cases/)"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kExe = SLOSH_STUDY_EXE;
const fs::path kSource = SLOSH_SOURCE_DIR;
// A tiny simulation: hydrostatic water, N = 8, 0.2 periods (~30 ms of simulated time).
const std::string kTinyRun = "run hydrostatic --N 8 --set time.periods=0.2 --threads 1 --quiet";
const std::string kTinyEnsemble =
    "ensemble hydrostatic --N 8 --reps 2 --periods 0.1 --threads 1 --quiet";

// The quick preset (the default study), pinned: harness/convergence_study.cpp says why these.
const std::string kQuickCase = "oil-forced";
const std::vector<int> kQuickN = {8, 10, 12};
constexpr int kQuickReps = 6;
constexpr double kQuickPeriods = 1.8;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

json read_json(const fs::path& p) { return json::parse(slurp(p)); }

struct Result {
  int code = -1;
  std::string out, err;
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    tmp_ = fs::temp_directory_path() /
           ("slosh_test_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(tmp_);
  }

  /// Runs `prefix exe args` in tmp_ with stdout/stderr captured.
  Result run(const std::string& args, const std::string& prefix = "") {
    return shell("cd '" + tmp_.string() + "' && " + prefix + "'" + kExe + "' " + args +
                 " >stdout.txt 2>stderr.txt");
  }

  /// Starts slosh-study ARGS in the background, waits (up to 60 s) until the shell test
  /// `ready` holds in the temporary folder (a state of the run, not a delay: a fixed delay was
  /// too short on a loaded machine), runs the shell commands `kills` on its pid $p, and waits.
  Result run_then_signal(const std::string& args, const std::string& ready,
                         const std::string& kills) {
    const std::string cmd = "cd '" + tmp_.string() + "' && ('" + kExe + "' " + args +
                            " >stdout.txt 2>stderr.txt & p=$!;"
                            " for i in $(seq 1200); do " + ready + " && break; sleep 0.05; done; " +
                            kills + "; wait $p)";
    return shell(cmd);
  }

  /// Runs a shell command that writes tmp_/stdout.txt and stderr.txt; its exit code (-1 if it
  /// did not exit) and those files.
  Result shell(const std::string& cmd) {
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(tmp_ / "stdout.txt");
    r.err = slurp(tmp_ / "stderr.txt");
    return r;
  }

  fs::path tmp_;
};

// ---- bad input: exit 2, one line naming what is wrong, nothing written ------------------------

struct BadInput {
  std::string args;
  std::string must_mention;
};

TEST_F(CliTest, BadInputExitsTwoWithAMessageAndLeavesReportsAlone) {
  {
    std::ofstream(tmp_ / "malformed.json") << "{\"tank\": {\"L\": 0.1,}";
    std::ofstream(tmp_ / "unknown_key.json") << "{\"tank\": {\"LL\": 0.1}}";
    std::ofstream(tmp_ / "duplicate_key.json") << "{\"fluid\": {\"rho0\": 1000, \"rho0\": 500}}";
    // 100 000 levels: read in full, such a file once took all the memory
    std::ofstream(tmp_ / "deep.json") << std::string(100000, '[') << std::string(100000, ']');
    // a case without "name" is named after its file, here too long to name a folder
    std::ofstream(tmp_ / (std::string(230, 'e') + ".json")) << "{}";
  }
  // An earlier report in the output directory must survive every failing invocation.
  fs::create_directories(tmp_ / "out");
  const std::string previous = "{\"schema\": \"slosh-study.run/1\", \"status\": \"ok\"}\n";
  std::ofstream(tmp_ / "out" / "run.json") << previous;
  const std::string out = " --out out";
  const std::vector<BadInput> cases = {
      {"frobnicate hydrostatic", "frobnicate"},
      {"run hydrostatic --frobnicate" + out, "--frobnicate"},
      {"run no-such-case" + out, "no-such-case"},
      {"run hydrostatic --set numerics.bogus=1" + out, "numerics.bogus"},
      {"run hydrostatic --set numerics.N=abc" + out, "numerics.N"},
      {"run hydrostatic --set fluid.mu=true" + out, "fluid.mu"},
      {"run hydrostatic --N 0" + out, "--N"},
      {"run hydrostatic --N -3" + out, "--N"},
      {"run hydrostatic --N 3" + out, "--N"},
      {"ensemble hydrostatic --reps 0" + out, "--reps"},
      {"run malformed.json" + out, "malformed.json"},
      {"run unknown_key.json" + out, "tank.LL"},
      {"run missing.json" + out, "missing.json"},
      {"run hydrostatic --out /proc/x", "/proc/x"},
      {"run hydrostatic --set numerics.N" + out, "numerics.N"},
      {"run hydrostatic --periods -1" + out, "--periods"},
      {"run hydrostatic --periods abc" + out, "--periods"},
      {"run hydrostatic --threads 0" + out, "--threads"},
      {"convergence hydrostatic --preset foo" + out, "foo"},
      {"convergence --preset foo --dry-run" + out, "--preset"},
      {"run hydrostatic --no-report" + out, "--no-report"},
      {"run hydrostatic --dry-run" + out, "--dry-run"},
      {"convergence hydrostatic --N 25,abc" + out, "abc"},
      {"convergence hydrostatic --N 8,8" + out, "--N"},
      {"ensemble hydrostatic --N 8,12" + out, "--N"},
      {"run hydrostatic --seed -1" + out, "--seed"},
      {"run hydrostatic --vtk-every 0" + out, "--vtk-every"},
      {"run hydrostatic --checkpoint-every -1" + out, "--checkpoint-every"},
      {"ensemble hydrostatic --checkpoint-every 1x" + out, "--checkpoint-every"},
      {"run" + out, "CASE"},
      {"run duplicate_key.json" + out, "fluid.rho0"},
      {"run hydrostatic --threads 100000" + out, "--threads"},
      {"ensemble hydrostatic --reps 100000000000" + out, "<= 2147483647"},
      {"convergence hydrostatic --N ''" + out, "--N"},
      {"convergence hydrostatic --N 12,10,8" + out, "strictly increasing"},
      {"run hydrostatic --out ''", "--out"},
      // an option where a value should be: the option without its value is named
      {"run hydrostatic --N --out out", "--N: expected a value, got the option '--out'"},
      {"ensemble hydrostatic --periods --reps 2 --out out", "--periods: expected a value"},
      {"run '' --out out", "CASE"},
      // geometry that no particle set fits: refused before anything runs
      {"run water-forced --set tank.meniscus_height=0.1" + out, "tank.meniscus_height"},
      {"run water-forced --set tank.L=1e-6 --set tank.meniscus_height=0" + out, "tank.L"},
      {"run water-forced --set tank.L=1e-6" + out, "tank.L"},
      // sizes past the neighbour lists' indices, or a search grid of absurd size
      {"run water-forced --N 8 --set tank.L=1e10" + out, "tank.L"},
      {"run water-forced --N 8 --set tank.L=1e308" + out, "tank.L"},
      {"run water-forced --N 8 --set tank.D=1e6" + out, "tank.D"},
      // the name makes the default output folder out/COMMAND-NAME
      {"run water-forced --set name=../../escape", "name"},
      {"run deep.json" + out, "nested deeper"},
      {"run hydrostatic --set fluid.g=1e400" + out, "out of range"},
      {"run hydrostatic --periods 0x1p-4" + out, "--periods"},
      // keys far from their physical range: a first step of 1e-303 s
      {"run water-forced --N 8 --periods 0.05 --set fluid.mu=1e300" + out, "fluid.mu"},
      {"run water-forced --N 8 --periods 0.05 --set numerics.cfl=1e-300" + out, "numerics.cfl"},
      {"run hydrostatic --periods 1 --set time.output_interval=1e-9" + out, "time.output_interval"},
      {"run hydrostatic --periods 1 --vtk-every 1e-7" + out, "--vtk-every"},
      // the file name is to blame, not the option applied last
      {"run " + std::string(230, 'e') + ".json --periods 0.1" + out, "give \"name\" in the file"},
      // input echoed in the message stays on its line
      {"run water-forced --set 'name=a\nb'" + out, "name: no control characters"},
      {"run water-forced --set 'fluid.name=" + std::string(201, 'x') + "'" + out, "fluid.name"},
      // outside the model: the liquid at rest compressed past 1.1 rho0, energies near overflow
      {"run water-forced --set fluid.c0=1e-3" + out, "fluid.c0"},
      {"run water-forced --set tank.D=2e6 --set tank.L=1e6 --set tank.fill_height=1e6" + out,
       "fluid.c0"},
      {"run water-forced --set fluid.rho0=1e300" + out, "fluid.rho0"},
      {"run taylor-green --set fluid.g=9.81" + out, "fluid.g"},
      {"run taylor-green --set motion.law=coupled" + out, "motion.law"},
      {"run water-forced --set numerics.implicit_tolerance=1e-300" + out,
       "numerics.implicit_tolerance"},
      {"run water-forced --set 'fluid={\"mu\": 1, \"mu\": 2}'" + out, "fluid.mu: given twice"},
      {"show no-such-case", "no-such-case"},
      {"", "command"},
  };
  for (const BadInput& c : cases) {
    SCOPED_TRACE(c.args);
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err.rfind("slosh-study: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.must_mention), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(slurp(tmp_ / "out" / "run.json"), previous);
  }
  // Nothing but the earlier report was written.
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp_ / "out"), fs::directory_iterator()), 1);
  EXPECT_FALSE(fs::exists(tmp_ / "out" / "series.csv"));
}

// A case whose first step is absurdly short is refused before any folder is made, by every
// command that would run it.
TEST_F(CliTest, AbsurdFirstStepMakesNoFolder) {
  const std::string keys = " water-forced --periods 0.05 --set fluid.mu=1e300 --quiet --out fresh";
  for (const std::string& args : {"run" + keys + " --N 8", "ensemble" + keys + " --N 8 --reps 2",
                                  "convergence" + keys + " --N 8,10 --reps 2",
                                  "convergence" + keys + " --N 8,10 --reps 2 --dry-run"}) {
    SCOPED_TRACE(args);
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("fluid.mu"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp_ / "fresh"));
  }
}

TEST_F(CliTest, LimitsOfTheMachineAreRefusedUpFront) {
  // More memory than the process may have, and more threads than --threads allows given
  // through OMP_NUM_THREADS: exit 2 and one line before anything is written (an earlier report
  // survives; a run of N = 2000 would otherwise fail part-way after removing it).
  fs::create_directories(tmp_ / "out");
  const std::string previous = "{\"schema\": \"slosh-study.run/1\", \"status\": \"ok\"}\n";
  std::ofstream(tmp_ / "out" / "run.json") << previous;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ulimit -v 1000000; ", "--N 2000"},
      {"OMP_NUM_THREADS=100000 ", "OMP_NUM_THREADS"},
      {"OMP_NUM_THREADS=2000,2 ", "OMP_NUM_THREADS"},
  };
  for (const auto& [prefix, mention] : cases) {
    SCOPED_TRACE(prefix);
    const Result r = run("run water-forced --N 2000 --periods 0.01 --set time.output_interval=0.01 "
                         "--quiet --out out", prefix);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("slosh-study: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(slurp(tmp_ / "out" / "run.json"), previous);
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp_ / "out"), fs::directory_iterator()), 1);
  // a usable OMP_NUM_THREADS is the default thread count
  const Result ok = run("run hydrostatic --N 8 --periods 0.02 --set time.output_interval=0.01 "
                        "--quiet --out ok", "OMP_NUM_THREADS=1 ");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(read_json(tmp_ / "ok" / "run.json")["threads"], 1);
}

// ---- informational commands -------------------------------------------------------------------

TEST_F(CliTest, CasesListsTheBuiltIns) {
  const Result r = run("cases");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"water-forced", "oil-forced", "water-coupled", "oil-coupled",
                           "hydrostatic", "taylor-green"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
}

TEST_F(CliTest, ShowPrintsTheResolvedCase) {
  const Result r = run("show water-forced");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out), read_json(kSource / "studies" / "cases" / "water-forced.json"));

  const Result s = run("show water-forced --set numerics.N=30 --set time.periods=3");
  ASSERT_EQ(s.code, 0) << s.err;
  const json j = json::parse(s.out);
  EXPECT_EQ(j["numerics"]["N"], 30);
  EXPECT_EQ(j["time"]["periods"], 3.0);

  // a string key takes its text as it is, JSON-like or not
  const Result t = run("show water-forced --set 'name={\"a\":1,\"a\":2}' "
                       "--set 'fluid.name=" + std::string(20, '[') + "x'");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(json::parse(t.out)["name"], "{\"a\":1,\"a\":2}");
  EXPECT_EQ(json::parse(t.out)["fluid"]["name"], std::string(20, '[') + "x");
  // a file whose name cannot name its case runs under the name that --set gives it
  const std::string file = std::string(230, 'e') + ".json";
  std::ofstream(tmp_ / file) << "{}";
  const Result n = run("show " + file + " --set name=short");
  ASSERT_EQ(n.code, 0) << n.err;
  EXPECT_EQ(json::parse(n.out)["name"], "short");
}

TEST_F(CliTest, VersionAndHelp) {
  const Result v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find(SLOSH_VERSION), std::string::npos) << v.out;
  for (const char* cmd : {"run", "ensemble", "convergence", "report", "cases", "show"}) {
    SCOPED_TRACE(cmd);
    const Result h = run(std::string(cmd) + " --version");
    EXPECT_EQ(h.code, 0) << h.err;
    EXPECT_NE(h.out.find(SLOSH_VERSION), std::string::npos) << h.out;
  }
  for (const char* cmd : {"", "run", "ensemble", "convergence", "report", "cases", "show"}) {
    SCOPED_TRACE(cmd);
    const Result h = run(std::string(cmd) + " --help");
    EXPECT_EQ(h.code, 0) << h.err;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << h.out;
  }
}

// ---- a short run ------------------------------------------------------------------------------

TEST_F(CliTest, RunWritesCompleteReports) {
  const Result r = run(kTinyRun + " --out r");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = read_json(tmp_ / "r" / "run.json");
  // the build: this source tree's commit (a git checkout), else "unknown"; never empty
  ASSERT_TRUE(j.contains("build"));
  EXPECT_FALSE(j["build"].get<std::string>().empty());
  EXPECT_EQ(j["dE_rule"], "max(E_K, E_P) at t = 0");  // the resting tank: A = 0
  for (const char* key : {"schema",
                          "version",
                          "case",
                          "case_hash",
                          "seed",
                          "N",
                          "dr",
                          "h",
                          "particles",
                          "steps",
                          "wall_seconds",
                          "threads",
                          "particle_steps_per_second",
                          "acoustic_throughput",
                          "peak_rss_bytes",
                          "bytes_per_particle",
                          "dE",
                          "T",
                          "M",
                          "status",
                          "message",
                          "series",
                          "balance",
                          "final",
                          "segments"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["schema"], "slosh-study.run/1");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["N"], 8);
  EXPECT_EQ(j["threads"], 1);
  EXPECT_EQ(j["case"]["numerics"]["N"], 8);
  EXPECT_GT(j["steps"].get<long>(), 0);
  EXPECT_EQ(j["balance"]["checked_steps"], j["steps"]);
  // throughputs: particles x steps and particles x (simulated time c0 / h) per wall second
  const double particles = j["particles"].get<double>(), wall = j["wall_seconds"].get<double>();
  ASSERT_GT(wall, 0.0);
  EXPECT_DOUBLE_EQ(j["particle_steps_per_second"].get<double>(),
                   particles * j["steps"].get<double>() / wall);
  EXPECT_DOUBLE_EQ(j["acoustic_throughput"].get<double>(),
                   particles * j["t_reached"].get<double>() *
                       j["case"]["fluid"]["c0"].get<double>() / j["h"].get<double>() / wall);
  // peak memory: at least the five state arrays of the particles, and its share per particle
  const double rss = j["peak_rss_bytes"].get<double>();
  EXPECT_GT(rss, 5 * 8 * particles);
  EXPECT_DOUBLE_EQ(j["bytes_per_particle"].get<double>(), rss / particles);
  EXPECT_TRUE(j["balance"]["passed"].get<bool>());
  for (const char* key : {"checked_steps", "max_abs_residual_over_dE", "tolerance", "passed"}) {
    EXPECT_TRUE(j["balance"].contains(key)) << key;
  }
  for (const char* key : {"E_diss_over_dE", "share_E_V", "share_E_V_turb", "share_E_N"}) {
    EXPECT_TRUE(j["final"].contains(key)) << key;
  }
  const json& s = j["series"];
  const std::size_t rows = s["t"].size();
  EXPECT_GE(rows, 2u);
  for (const char* key : {"t", "t_over_T", "E_K", "E_P", "E_C", "E_V", "E_V_turb", "E_delta",
                          "E_shift", "E_N", "E_ext", "E_diss", "E_diss_over_dE", "residual", "F_y",
                          "y_tank", "v_tank", "a_tank", "W_ext_dyn"}) {
    ASSERT_TRUE(s.contains(key)) << key;
    EXPECT_EQ(s[key].size(), rows) << key;
  }
  // the step counts from t = 0: none at the first row, rising, and the run's totals at the last
  ASSERT_TRUE(s.contains("steps") && s.contains("acoustic_steps"));
  EXPECT_EQ(s["steps"][0].get<double>(), 0.0);
  EXPECT_EQ(s["acoustic_steps"][0].get<double>(), 0.0);
  for (std::size_t r = 1; r < rows; ++r) {
    EXPECT_GT(s["steps"][r].get<double>(), s["steps"][r - 1].get<double>()) << r;
    EXPECT_GT(s["acoustic_steps"][r].get<double>(), s["acoustic_steps"][r - 1].get<double>()) << r;
  }
  EXPECT_EQ(s["steps"][rows - 1].get<double>(), j["steps"].get<double>());
  EXPECT_DOUBLE_EQ(s["acoustic_steps"][rows - 1].get<double>(),
                   j["time_step"]["acoustic_steps"].get<double>());
  // series.csv: the same columns in a header row, then one line per row.
  std::istringstream csv(slurp(tmp_ / "r" / "series.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::vector<std::string> names;
  for (std::size_t a = 0, b; a <= header.size(); a = b + 1) {
    b = header.find(',', a);
    if (b == std::string::npos) b = header.size();
    names.push_back(header.substr(a, b - a));
  }
  std::vector<std::string> keys;
  for (const auto& [k, v] : s.items()) keys.push_back(k);
  std::vector<std::string> sorted_names = names;
  std::sort(sorted_names.begin(), sorted_names.end());
  EXPECT_EQ(sorted_names, keys);  // nlohmann keeps keys sorted
  std::size_t lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, rows);
  EXPECT_EQ(slurp(tmp_ / "r" / "tank_motion.csv").rfind("t,y,v,a\n", 0), 0u);
}

TEST_F(CliTest, IdenticalRunsGiveIdenticalSeries) {
  ASSERT_EQ(run(kTinyRun + " --out a").code, 0);
  ASSERT_EQ(run(kTinyRun + " --out b").code, 0);
  const json a = read_json(tmp_ / "a" / "run.json"), b = read_json(tmp_ / "b" / "run.json");
  EXPECT_EQ(a["series"].dump(), b["series"].dump());
  EXPECT_EQ(a["case_hash"], b["case_hash"]);
  ASSERT_EQ(run(kTinyRun + " --seed 7 --out c").code, 0);
  EXPECT_NE(read_json(tmp_ / "c" / "run.json")["case_hash"], a["case_hash"]);
}

TEST_F(CliTest, RunWritesVtkSnapshots) {
  const Result r = run(kTinyRun + " --vtk-every 0.1 --out v");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string pvd = slurp(tmp_ / "v" / "vtk" / "run.pvd");
  EXPECT_NE(pvd.find("snapshot_00002.vtu"), std::string::npos) << pvd;
  const std::string vtu = slurp(tmp_ / "v" / "vtk" / "snapshot_00001.vtu");
  for (const char* field : {"\"rho\"", "\"p\"", "\"u\"", "\"delta_u\"", "\"mu_T_over_mu\"",
                            "\"vorticity\"", "\"free_surface\"", "\"id\""}) {
    EXPECT_NE(vtu.find(std::string("Name=") + field), std::string::npos) << field;
  }
  // refreshing the fields for the snapshots must not change the run
  ASSERT_EQ(run(kTinyRun + " --out nv").code, 0);
  EXPECT_EQ(read_json(tmp_ / "v" / "run.json")["series"].dump(),
            read_json(tmp_ / "nv" / "run.json")["series"].dump());
}

TEST_F(CliTest, FailedRunStillWritesItsReport) {
  // A balance tolerance no run can meet: exit 3, and run.json says what happened.
  const Result r = run(kTinyRun + " --set balance.tolerance=1e-300 --out f");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("balance"), std::string::npos) << r.err;
  const json j = read_json(tmp_ / "f" / "run.json");
  EXPECT_EQ(j["status"], "balance-failed");
  EXPECT_FALSE(j["balance"]["passed"].get<bool>());
  EXPECT_TRUE(j.contains("fail_step"));
  EXPECT_TRUE(j.contains("fail_time"));
  EXPECT_FALSE(j["message"].get<std::string>().empty());

  // A time step that may not shrink at all: the first step that shortens it "diverges".
  // With a checkpoint after every step, the ones before the failure are removed with it.
  const Result d = run(
      "run water-forced --N 8 --periods 0.2 --set numerics.dt_collapse=0.999 --quiet --out d "
      "--checkpoint-every 1e-9");
  EXPECT_EQ(d.code, 4) << d.err;
  EXPECT_FALSE(fs::exists(tmp_ / "d" / "checkpoint.bin"));  // a failed run is not continued
  EXPECT_NE(d.err.find("step"), std::string::npos) << d.err;
  const json k = read_json(tmp_ / "d" / "run.json");
  EXPECT_EQ(k["status"], "diverged");
  EXPECT_EQ(k["fail_step"], k["steps"]);
  EXPECT_GE(k["fail_step"].get<long>(), 2);  // so step 1 wrote a checkpoint to be removed
  EXPECT_TRUE(k["balance"]["passed"].get<bool>());  // it held over the steps before

  // A run that fails in its first step has checked nothing: no verdict on the balance.
  const Result e = run("run water-forced --N 8 --periods 0.05 --threads 1 --quiet "
                       "--set motion.A=1e6 --out e");
  EXPECT_EQ(e.code, 4) << e.err;
  EXPECT_NE(e.err.find("step 1,"), std::string::npos) << e.err;
  const json m = read_json(tmp_ / "e" / "run.json");
  EXPECT_EQ(m["balance"]["checked_steps"], 0);
  EXPECT_TRUE(m["balance"]["passed"].is_null()) << m["balance"].dump();
  EXPECT_TRUE(m["balance"]["max_abs_residual_over_dE"].is_null()) << m["balance"].dump();
}

TEST_F(CliTest, RelativeMotionFileIsTheCaseFilesNeighbour) {
  fs::create_directories(tmp_ / "cases");
  std::ofstream(tmp_ / "cases" / "recorded.json")
      << R"({"base": "water-forced", "motion": {"law": "file", "file": "m.csv"}})";
  const Result r = run("show cases/recorded.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["motion"]["file"], "cases/m.csv");
  // an absolute path stays as it is; --set takes the working directory's view
  const Result a = run("show cases/recorded.json --set motion.file=/data/m.csv");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(json::parse(a.out)["motion"]["file"], "/data/m.csv");
  const Result w = run("show cases/recorded.json --set motion.file=here.csv");
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_EQ(json::parse(w.out)["motion"]["file"], "here.csv");
  // a folder in its place is named as such
  fs::create_directories(tmp_ / "cases" / "m.csv");
  const Result d = run("run cases/recorded.json --N 8 --periods 0.05 --out o");
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("not a regular file"), std::string::npos) << d.err;
}

// ---- checkpoints -------------------------------------------------------------------------------

TEST_F(CliTest, RunContinuesFromItsCheckpoint) {
  const std::string tiny = "run water-forced --N 8 --threads 1 --quiet";
  ASSERT_EQ(run(tiny + " --periods 0.2 --out whole").code, 0);
  // a shorter run leaves its final checkpoint; the longer run of the same case continues it
  ASSERT_EQ(run(tiny + " --periods 0.1 --out ext").code, 0);
  ASSERT_TRUE(fs::exists(tmp_ / "ext" / "checkpoint.bin"));
  const Result r = run("run water-forced --N 8 --threads 2 --periods 0.2 --out ext");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("continuing"), std::string::npos) << r.err;
  const json a = read_json(tmp_ / "whole" / "run.json"), b = read_json(tmp_ / "ext" / "run.json");
  EXPECT_EQ(a["series"].dump(), b["series"].dump());
  EXPECT_EQ(a["steps"], b["steps"]);
  EXPECT_EQ(a["balance"].dump(), b["balance"].dump());
  EXPECT_EQ(slurp(tmp_ / "whole" / "series.csv"), slurp(tmp_ / "ext" / "series.csv"));
  ASSERT_EQ(b["segments"].size(), 2u);
  EXPECT_EQ(b["segments"][0]["steps_from"], 0);
  EXPECT_EQ(b["segments"][0]["steps_to"], b["segments"][1]["steps_from"]);
  EXPECT_EQ(b["segments"][1]["steps_to"], b["steps"]);
  EXPECT_EQ(b["segments"][0]["threads"], 1);
  EXPECT_EQ(b["segments"][1]["threads"], 2);
  EXPECT_EQ(a["segments"].size(), 1u);

  // another seed's checkpoint is not continued: a fresh start, said on stderr
  fs::create_directories(tmp_ / "other");
  fs::copy_file(tmp_ / "ext" / "checkpoint.bin", tmp_ / "other" / "checkpoint.bin");
  const Result o = run("run water-forced --N 8 --threads 1 --periods 0.1 --seed 9 --out other");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("not continuing"), std::string::npos) << o.err;
  EXPECT_EQ(read_json(tmp_ / "other" / "run.json")["segments"].size(), 1u);

  // --checkpoint-every 0 writes none
  ASSERT_EQ(run(tiny + " --periods 0.1 --checkpoint-every 0 --out none").code, 0);
  EXPECT_FALSE(fs::exists(tmp_ / "none" / "checkpoint.bin"));
}

TEST_F(CliTest, DamagedCheckpointIsAnInputError) {
  fs::create_directories(tmp_ / "d");
  std::ofstream(tmp_ / "d" / "checkpoint.bin") << "SLOSHCK\nnot really";
  const Result r = run(kTinyRun + " --out d");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("slosh-study: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("checkpoint.bin"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(tmp_ / "d" / "run.json"));

  // a folder where the checkpoint goes
  fs::create_directories(tmp_ / "f" / "checkpoint.bin");
  const Result f = run(kTinyRun + " --out f");
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.err.find("checkpoint.bin: not a regular file"), std::string::npos) << f.err;
  EXPECT_EQ(std::count(f.err.begin(), f.err.end(), '\n'), 1) << f.err;
  EXPECT_FALSE(fs::exists(tmp_ / "f" / "run.json"));
  EXPECT_EQ(slurp(tmp_ / "d" / "checkpoint.bin"), "SLOSHCK\nnot really");  // left alone
}

TEST_F(CliTest, SignalStopsTheRunWithACheckpointAndItContinues) {
  // SIGTERM into a run of 3 periods (about 15 s on one core here, so it cannot finish): exit
  // 143, a checkpoint and no run.json. The signal goes once the run has written its first
  // periodic checkpoint (0.2 s of stepping: it has taken steps, whatever the machine's load; a
  // fixed delay was too short on a loaded machine). The checkpoint continues to 0.2 T, an
  // output time of both runs, and ends in the bits of a run of 0.2 T from the start.
  const std::string args = "run water-forced --N 16 --quiet";
  const Result s = run_then_signal(args + " --periods 3 --threads 1 --checkpoint-every 0.2 --out s",
                                   "[ -f s/checkpoint.bin ]", "kill -TERM $p");
  ASSERT_EQ(s.code, 128 + 15) << s.err;
  EXPECT_NE(s.err.find("checkpoint"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("rerun the same command"), std::string::npos) << s.err;
  // one line: the new line that ends a progress line comes only on a terminal
  EXPECT_EQ(std::count(s.err.begin(), s.err.end(), '\n'), 1) << s.err;
  EXPECT_TRUE(fs::exists(tmp_ / "s" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(tmp_ / "s" / "run.json"));
  const Result c = run(args + " --periods 0.2 --threads 2 --out s");
  ASSERT_EQ(c.code, 0) << c.err;
  ASSERT_EQ(run(args + " --periods 0.2 --threads 1 --out whole").code, 0);
  const json a = read_json(tmp_ / "whole" / "run.json"), b = read_json(tmp_ / "s" / "run.json");
  EXPECT_EQ(a["series"].dump(), b["series"].dump());
  EXPECT_EQ(a["steps"], b["steps"]);
  ASSERT_EQ(b["segments"].size(), 2u);
  EXPECT_GT(b["segments"][0]["steps_to"].get<long>(), 0);
}

TEST_F(CliTest, SignalMessageOnATerminalFollowsTheProgressLineWithoutABlankLine) {
  // On a terminal (a pseudo-terminal from util-linux's `script`) the progress line is ended by
  // one new line and the message follows at once; with --quiet no line precedes the message.
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1)";
  {
    std::ofstream inner(tmp_ / "inner.sh");
    inner << "'" << kExe << "' run water-forced --N 16 --threads 1 --periods 3 "
          << "--checkpoint-every 0.2 $Q --out \"$OUT\" & p=$!\n"
          << "for i in $(seq 1200); do [ -f \"$OUT/checkpoint.bin\" ] && break; sleep 0.05; done\n"
          << "kill -TERM $p; wait $p; echo \"rc=$?\"\n";
  }
  for (const std::string quiet : {"--quiet", ""}) {
    const std::string out = quiet.empty() ? "loud" : "quiet";
    const Result r = shell("cd '" + tmp_.string() + "' && Q='" + quiet + "' OUT=" + out +
                           " script -qec 'sh inner.sh' " + out + ".txt >stdout.txt 2>stderr.txt");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string ts = slurp(tmp_ / (out + ".txt"));
    EXPECT_NE(ts.find("rc=143"), std::string::npos) << ts;
    const std::size_t msg = ts.find("slosh-study: run stopped by signal 15");
    ASSERT_NE(msg, std::string::npos) << ts;
    // the terminal's text before the message, after script's header line
    const std::size_t header_end = ts.find('\n');
    ASSERT_LT(header_end, msg) << ts;
    const std::string before = ts.substr(header_end + 1, msg - header_end - 1);
    if (quiet.empty()) {
      ASSERT_FALSE(before.empty()) << ts;
      EXPECT_EQ(before.find("\r\n"), before.size() - 2) << "one new line, at the end: " << ts;
      EXPECT_NE(before.find("t/T = "), std::string::npos) << ts;
    } else {
      EXPECT_EQ(before, "") << ts;
    }
  }
}

TEST_F(CliTest, HangupStopsTheRunWithACheckpointUnlessIgnoredAtStart) {
  // A closed terminal (SIGHUP) checkpoints like SIGTERM: exit 129 and a checkpoint. The tests
  // themselves may run with SIGHUP ignored (under nohup), which the run would inherit: the
  // default disposition is restored for this part, and the tests' own put back after it.
  const std::string args = "run water-forced --N 16 --quiet --threads 1";
  struct sigaction dfl {}, saved {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ASSERT_EQ(sigaction(SIGHUP, &dfl, &saved), 0);
  const Result h = run(args + " --periods 3 --out h", "timeout --preserve-status -s HUP 0.7 ");
  sigaction(SIGHUP, &saved, nullptr);
  ASSERT_EQ(h.code, 128 + 1) << h.err;
  EXPECT_NE(h.err.find("signal 1"), std::string::npos) << h.err;
  EXPECT_TRUE(fs::exists(tmp_ / "h" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(tmp_ / "h" / "run.json"));
  // Under nohup (SIGHUP ignored at start) the same signal leaves the run alone: it finishes.
  // 0.3 T at N = 16 takes 0.8-1.5 s here, so the signal comes while it runs (checked below).
  const Result n =
      run(args + " --periods 0.3 --out n", "timeout --preserve-status -s HUP 0.3 nohup ");
  ASSERT_EQ(n.code, 0) << n.err;
  const json r = read_json(tmp_ / "n" / "run.json");
  EXPECT_EQ(r["status"], "ok");
  EXPECT_GT(r["wall_seconds"].get<double>(), 0.3);
}

TEST_F(CliTest, RepeatedSignalWithinASecondIsOneRequest) {
  // `timeout`, `kill -- -PGID` and batch systems send a signal to the process and to its group:
  // two copies microseconds apart. The second must not kill the run before its checkpoint (CI
  // saw exactly that with `timeout -s HUP`: exit 129, no checkpoint). Here the shell sends SIGTERM
  // then SIGHUP back to back; with an idle core the first is often handled before the second
  // comes (the old SA_RESETHAND handler then died of the second in about half the tries here).
  // The signals go once the run has made its output folder (after the handlers are installed;
  // a fixed delay of 0.7 s was too short on a loaded machine: the default action killed it).
  const Result r = run_then_signal("run water-forced --N 16 --quiet --threads 1 --periods 3 --out t",
                                   "[ -d t ]", "kill -TERM $p; kill -HUP $p 2>/dev/null");
  const std::string& err = r.err;
  // The first signal delivered is the request. Usually SIGTERM; when both are pending at once
  // (the process was descheduled between the two kills, as on a loaded machine), the kernel
  // delivers the lower-numbered SIGHUP first. Either way the exit code and the message name
  // the same one signal, and the second did not end the run before its checkpoint.
  const int code = r.code;
  ASSERT_TRUE(code == 128 + 15 || code == 128 + 1) << code << ": " << err;
  EXPECT_NE(err.find("signal " + std::to_string(code - 128) + ":"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(tmp_ / "t" / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(tmp_ / "t" / "run.json"));
}

// What a killed run left half-written (temp files of its atomic writes, the folder probe) is
// removed by the next run in that folder: this machine's files of dead processes only.
TEST_F(CliTest, KilledRunsTemporaryFilesAreRemovedByTheNextRun) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);  // a process id that is no longer alive
  const std::string dead = std::to_string(child), live = std::to_string(::getpid());
  const std::string host = slosh::host_tag();
  const fs::path out = tmp_ / "k";
  fs::create_directories(out);
  const std::vector<std::string> stale = {"checkpoint.bin.tmp." + host + "." + dead + ".0",
                                          "series.csv.tmp." + dead + ".3",  // the older form
                                          ".slosh-probe." + host + "." + dead};
  const std::vector<std::string> kept = {"run.json.tmp." + host + "." + live + ".0",
                                         "run.json.tmp.elsewhere." + dead + ".0",
                                         "notes.tmp." + dead + ".1",  // not a slosh output
                                         "notes.tmp.txt"};
  // written 10 minutes ago (a temp file younger than 5 minutes may be a live write)
  const auto ago = fs::file_time_type::clock::now() - std::chrono::minutes(10);
  for (const auto& name : stale) std::ofstream(out / name) << "half";
  for (const auto& name : kept) std::ofstream(out / name) << "half";
  for (const auto& entry : fs::directory_iterator(out)) fs::last_write_time(entry.path(), ago);
  const std::string fresh = "series.csv.tmp." + host + "." + dead + ".7";  // just now
  std::ofstream(out / fresh) << "half";
  ASSERT_EQ(run(kTinyRun + " --out k").code, 0);
  for (const auto& name : stale) EXPECT_FALSE(fs::exists(out / name)) << name;
  for (const auto& name : kept) EXPECT_TRUE(fs::exists(out / name)) << name;
  EXPECT_TRUE(fs::exists(out / fresh));
  EXPECT_TRUE(fs::exists(out / "run.json"));
}

// A report name taken by a directory is refused before the run, not after it.
TEST_F(CliTest, ReportNameTakenByADirectoryIsRefusedUpFront) {
  fs::create_directories(tmp_ / "d" / "run.json");
  const Result r = run(kTinyRun + " --out d");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("run.json: not a regular file (a directory)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp_ / "d" / "checkpoint.bin"));  // nothing ran
  fs::create_directories(tmp_ / "e" / "ensemble.json");
  const Result e = run(kTinyEnsemble + " --out e");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("ensemble.json: not a regular file"), std::string::npos) << e.err;
  EXPECT_FALSE(fs::exists(tmp_ / "e" / "members"));
  fs::create_directories(tmp_ / "c" / "N10" / "ensemble.json");  // a level's report
  const Result c = run("convergence hydrostatic --N 8,9,10 --reps 1 --periods 0.1 --threads 1 "
                       "--quiet --no-report --out c");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.err.find("N10/ensemble.json: not a regular file"), std::string::npos) << c.err;
  EXPECT_FALSE(fs::exists(tmp_ / "c" / "N8"));
}

TEST_F(CliTest, ContinuingNeedsTheSameSnapshotInterval) {
  // VTK snapshot times cap the time steps, so a checkpoint continues only with its interval
  const std::string args = "run water-forced --N 8 --threads 1 --quiet --vtk-every 0.05";
  ASSERT_EQ(run(args + " --periods 0.1 --out v").code, 0);
  const Result r = run("run water-forced --N 8 --threads 1 --quiet --periods 0.2 --out v");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--vtk-every"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(tmp_ / "v" / "run.json"));  // bad input: the earlier report stays
  const Result ok = run(args + " --periods 0.2 --out v");
  ASSERT_EQ(ok.code, 0) << ok.err;
  const std::string pvd = slurp(tmp_ / "v" / "vtk" / "run.pvd");
  EXPECT_NE(pvd.find("snapshot_00004.vtu"), std::string::npos) << pvd;  // 0, 0.05, ..., 0.2
  EXPECT_EQ(pvd.find("snapshot_00005.vtu"), std::string::npos) << pvd;
  // the other way round, without --quiet: one line saying both, and no VTK folder made
  const std::string plain = "run water-forced --N 8 --threads 1 --out w";
  ASSERT_EQ(run(plain + " --quiet --periods 0.1").code, 0);
  const Result asked = run(plain + " --periods 0.2 --vtk-every 0.05");
  EXPECT_EQ(asked.code, 2);
  EXPECT_EQ(std::count(asked.err.begin(), asked.err.end(), '\n'), 1) << asked.err;
  EXPECT_NE(asked.err.find("written with no --vtk-every, asked for --vtk-every 0.05"),
            std::string::npos)
      << asked.err;
  EXPECT_FALSE(fs::exists(tmp_ / "w" / "vtk"));
}

TEST_F(CliTest, ReportRunsTheScriptAndMapsItsFailures) {
  ASSERT_EQ(run(kTinyRun + " --out r").code, 0);
  if (::access("/usr/bin/python3", X_OK) == 0 &&
      std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") == 0) {
    const Result ok = run("report r", "MPLCONFIGDIR='" + tmp_.string() + "' ");
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_TRUE(fs::exists(tmp_ / "r" / "report.html"));
  }
  // A script that cannot import matplotlib exits 3: the command says so and exits 2.
  std::ofstream(tmp_ / "no_mpl.py") << "import sys\nsys.exit(3)\n";
  const Result no_mpl = run("report r", "SLOSH_REPORT_SCRIPT=no_mpl.py ");
  EXPECT_EQ(no_mpl.code, 2);
  EXPECT_NE(no_mpl.err.find("matplotlib"), std::string::npos) << no_mpl.err;
  const Result missing = run("report r", "SLOSH_REPORT_SCRIPT=/nonexistent/make_report.py ");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/make_report.py"), std::string::npos) << missing.err;
}

// The script is found from a binary outside the build tree: in the install layout
// (PREFIX/bin/slosh-study with PREFIX/share/slosh/reports/make_report.py), and otherwise at the
// source tree recorded when the build was configured.
TEST_F(CliTest, ReportFindsItsScriptFromABinaryOutsideTheTree) {
  ASSERT_EQ(run(kTinyRun + " --out r").code, 0);
  const fs::path prefix = tmp_ / "prefix";
  fs::create_directories(prefix / "bin");
  fs::copy_file(kExe, prefix / "bin" / "slosh-study");
  fs::permissions(prefix / "bin" / "slosh-study", fs::perms::owner_all);
  auto report_with_copy = [&] {
    const std::string cmd = "cd '" + tmp_.string() + "' && '" + (prefix / "bin" / "slosh-study").string() +
                            "' report r >stdout.txt 2>stderr.txt";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  // no share/ beside it: the configured source tree's script (it runs, or says what it lacks)
  const int code = report_with_copy();
  const std::string err = slurp(tmp_ / "stderr.txt");
  EXPECT_EQ(err.find("cannot find"), std::string::npos) << err;
  EXPECT_TRUE(code == 0 || err.find("matplotlib") != std::string::npos) << code << ": " << err;
  // the install layout wins over the configured paths
  fs::create_directories(prefix / "share" / "slosh" / "reports");
  std::ofstream(prefix / "share" / "slosh" / "reports" / "make_report.py")
      << "import pathlib, sys\npathlib.Path('installed-script-ran').write_text('yes')\n";
  EXPECT_EQ(report_with_copy(), 0) << slurp(tmp_ / "stderr.txt");
  EXPECT_TRUE(fs::exists(tmp_ / "installed-script-ran"));
}

// ---- ensembles --------------------------------------------------------------------------------

/// The statistics of an ensemble.json (what must not change on resume or under MPI).
json statistics(const json& e) {
  json s;
  for (const char* key : {"N", "reps", "seeds", "members", "t_over_T", "E_diss_over_dE", "F_y",
                          "y_tank", "W_ext_dyn", "F_y_filtered", "final", "case"}) {
    s[key] = e.value(key, json(nullptr));
  }
  return s;
}

TEST_F(CliTest, EnsembleWritesStatisticsAndResumes) {
  ASSERT_EQ(run(kTinyEnsemble + " --out e").code, 0);
  const json e1 = read_json(tmp_ / "e" / "ensemble.json");
  EXPECT_EQ(e1["schema"], "slosh-study.ensemble/1");
  EXPECT_EQ(e1["reps"], 2);
  EXPECT_EQ(e1["members"], json({"members/0", "members/1"}));
  const std::size_t n = e1["t_over_T"].size();
  EXPECT_EQ(n, 6u);  // 0.1 periods at the output interval 0.02
  for (const char* key : {"E_diss_over_dE", "F_y", "y_tank", "W_ext_dyn"}) {
    EXPECT_EQ(e1[key]["mean"].size(), n) << key;
    EXPECT_EQ(e1[key]["std"].size(), n) << key;
  }
  EXPECT_TRUE(e1["final"]["E_diss_over_dE"]["mean"].is_number());
  EXPECT_NE(e1["seeds"][0], e1["seeds"][1]);
  for (const auto& m : e1["member_status"]) EXPECT_FALSE(m["reused"].get<bool>());

  // Rerun: both members are reused (their files untouched), the statistics are identical.
  const std::string run0 = slurp(tmp_ / "e" / "members" / "0" / "run.json");
  ASSERT_EQ(run(kTinyEnsemble + " --out e").code, 0);
  const json e2 = read_json(tmp_ / "e" / "ensemble.json");
  for (const auto& m : e2["member_status"]) EXPECT_TRUE(m["reused"].get<bool>());
  EXPECT_EQ(statistics(e2), statistics(e1));
  EXPECT_EQ(slurp(tmp_ / "e" / "members" / "0" / "run.json"), run0);

  // Without member 1's run.json only member 1 runs again.
  fs::remove(tmp_ / "e" / "members" / "1" / "run.json");
  ASSERT_EQ(run(kTinyEnsemble + " --out e").code, 0);
  const json e3 = read_json(tmp_ / "e" / "ensemble.json");
  EXPECT_TRUE(e3["member_status"][0]["reused"].get<bool>());
  EXPECT_FALSE(e3["member_status"][1]["reused"].get<bool>());
  EXPECT_EQ(statistics(e3), statistics(e1));

  // A member whose run.json is whole but whose series was cut short (edited by hand) runs
  // again instead of being reused and failing the statistics.
  {
    json m1 = read_json(tmp_ / "e" / "members" / "1" / "run.json");
    for (auto& [name, col] : m1["series"].items()) col.erase(col.begin() + 3, col.end());
    std::ofstream(tmp_ / "e" / "members" / "1" / "run.json") << m1.dump(1);
  }
  const Result cut = run(kTinyEnsemble + " --out e");
  ASSERT_EQ(cut.code, 0) << cut.err;
  const json e3b = read_json(tmp_ / "e" / "ensemble.json");
  EXPECT_TRUE(e3b["member_status"][0]["reused"].get<bool>());
  EXPECT_FALSE(e3b["member_status"][1]["reused"].get<bool>());
  EXPECT_EQ(statistics(e3b), statistics(e1));

  // A different case (another seed) does not reuse anything.
  ASSERT_EQ(run(kTinyEnsemble + " --seed 5 --out e").code, 0);
  const json e4 = read_json(tmp_ / "e" / "ensemble.json");
  for (const auto& m : e4["member_status"]) EXPECT_FALSE(m["reused"].get<bool>());
  EXPECT_NE(e4["seeds"], e1["seeds"]);

  // A member of the same version from another build is reused, and the ensemble says that
  // its statistics mix builds.
  const auto mentions_builds = [](const json& e) {
    for (const auto& note : e["notes"])
      if (note.get<std::string>().find("builds") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(mentions_builds(e4)) << e4["notes"].dump();
  json m0 = read_json(tmp_ / "e" / "members" / "0" / "run.json");
  m0["build"] = "another-build";
  std::ofstream(tmp_ / "e" / "members" / "0" / "run.json") << m0.dump(1);
  ASSERT_EQ(run(kTinyEnsemble + " --seed 5 --out e").code, 0);
  const json e5 = read_json(tmp_ / "e" / "ensemble.json");
  for (const auto& m : e5["member_status"]) EXPECT_TRUE(m["reused"].get<bool>());
  EXPECT_TRUE(mentions_builds(e5)) << e5["notes"].dump();
  EXPECT_EQ(statistics(e5), statistics(e4));
}

TEST_F(CliTest, EnsembleListsFailedMembers) {
  const Result r = run(kTinyEnsemble + " --set balance.tolerance=1e-300 --out e");
  EXPECT_EQ(r.code, 3) << r.err;
  const json e = read_json(tmp_ / "e" / "ensemble.json");
  EXPECT_EQ(e["status"], "balance-failed");
  EXPECT_EQ(e["members_in_statistics"], 0);
  EXPECT_EQ(e["excluded_members"].size(), 2u);
  EXPECT_TRUE(e["final"]["E_diss_over_dE"]["mean"].is_null());
  for (const auto& m : e["member_status"]) EXPECT_EQ(m["status"], "balance-failed");
}

TEST_F(CliTest, ConvergenceWritesItsReport) {
  const Result r =
      run("convergence hydrostatic --N 8,9,10 --reps 1 --periods 0.1 --threads 1 --quiet --no-report "
          "--out c");
  ASSERT_EQ(r.code, 0) << r.err;
  const json c = read_json(tmp_ / "c" / "convergence.json");
  EXPECT_EQ(c["schema"], "slosh-study.convergence/1");
  EXPECT_EQ(c["N"], json({8, 9, 10}));
  ASSERT_EQ(c["levels"].size(), 3u);
  for (const auto& level : c["levels"]) {
    EXPECT_TRUE(fs::exists(tmp_ / "c" / level["path"].get<std::string>() / "ensemble.json"));
    EXPECT_TRUE(level["final_E_diss_over_dE"]["mean"].is_number());
  }
  for (const char* key : {"p", "status", "reason", "method", "quantity", "r21", "r32"}) {
    EXPECT_TRUE(c["observed_order"].contains(key)) << key;
  }
  EXPECT_EQ(c["observed_order"]["method"], "celik2008-three-level");
  EXPECT_EQ(c["observed_order_history"]["method"], "l2-norm-history");
  // the levels used, finest first, as the integers of "N"
  EXPECT_EQ(c["observed_order"]["N_used"].dump(), "[10,9,8]");
  EXPECT_TRUE(c["richardson"].contains("value"));
  EXPECT_EQ(c["gci"]["safety_factor"], 1.25);
}

// The default study (`slosh-study convergence`, the quick preset) as resolved by the command
// line: case, levels, members and window. A change of the default has to change this test
// and the README's account of why (harness/convergence_study.cpp).
TEST_F(CliTest, QuickPresetIsTheDefaultStudy) {
  const Result r = run("convergence --dry-run --out c");
  ASSERT_EQ(r.code, 0) << r.err;
  const json plan = json::parse(r.out);
  EXPECT_EQ(plan["schema"], "slosh-study.plan/1");
  EXPECT_EQ(plan["preset"], "quick");
  EXPECT_EQ(plan["case"]["name"], kQuickCase);
  EXPECT_EQ(plan["N"], json(kQuickN));
  EXPECT_EQ(plan["reps"], kQuickReps);
  EXPECT_EQ(plan["periods"], kQuickPeriods);
  EXPECT_EQ(plan["case"]["time"]["periods"], kQuickPeriods);
  EXPECT_EQ(plan["case"]["ensemble"]["N_list"], json(kQuickN));
  EXPECT_EQ(plan["case"]["ensemble"]["reps"], kQuickReps);
  EXPECT_FALSE(plan["why"].get<std::string>().empty());
  EXPECT_FALSE(fs::exists(tmp_ / "c")) << "a dry run wrote its output folder";
  // --preset quick says the same; explicit options still win over the preset.
  EXPECT_EQ(json::parse(run("convergence --preset quick --dry-run --out c").out), plan);
  const json smaller = json::parse(run("convergence --N 8,10 --reps 2 --dry-run").out);
  EXPECT_EQ(smaller["N"], json({8, 10}));
  EXPECT_EQ(smaller["reps"], 2);
  EXPECT_EQ(smaller["periods"], kQuickPeriods);
  // a size per level, finer levels more particles and more steps
  ASSERT_EQ(plan["levels"].size(), kQuickN.size());
  for (std::size_t i = 0; i < kQuickN.size(); ++i) {
    const json& level = plan["levels"][i];
    EXPECT_EQ(level["N"], kQuickN[i]);
    if (i == 0) continue;
    const json& coarser = plan["levels"][i - 1];
    EXPECT_GT(level["particles"].get<long>(), coarser["particles"].get<long>());
    EXPECT_GT(level["steps_at_first_dt"].get<double>(), coarser["steps_at_first_dt"].get<double>());
  }
}

// A dry run's size of a level is that of the run: its particles, and for a liquid at rest
// (dt constant) its steps; the step is the first step's limit.
TEST_F(CliTest, DryRunSizesTheLevelAsItRuns) {
  const std::string args = "ensemble hydrostatic --N 8 --reps 1 --periods 0.1 --threads 1 --quiet";
  const Result dry = run(args + " --dry-run --out e");
  ASSERT_EQ(dry.code, 0) << dry.err;
  ASSERT_FALSE(fs::exists(tmp_ / "e"));
  const json level = json::parse(dry.out)["levels"].at(0);
  ASSERT_EQ(run(args + " --out e").code, 0);
  const json member = read_json(tmp_ / "e" / "members" / "0" / "run.json");
  EXPECT_EQ(level["N"], 8);
  EXPECT_EQ(level["particles"], member["particles"]);
  ASSERT_TRUE(level["steps_at_first_dt"].is_number_integer());
  const long steps = level["steps_at_first_dt"];
  EXPECT_EQ(steps, std::ceil(0.1 * member["T"].get<double>() / level["first_dt"].get<double>()));
  EXPECT_NEAR(member["steps"].get<double>(), steps, 0.02 * steps + 1.0);
  EXPECT_EQ(level["particle_steps_at_first_dt"], steps * member["particles"].get<long>());
  const std::string limit = level["first_dt_limit"];
  EXPECT_TRUE(member["time_step"]["limited_by"].contains(limit)) << limit;
}

/// Rewrites every member's E_diss/dE (its final value and its series, scaled by t/t_end)
/// so that the level's ensemble mean is phi(N), with a spread across the members that
/// cancels in the mean.
void make_synthetic(const fs::path& study, const std::vector<int>& Ns, int reps,
                    double (*phi)(int)) {
  for (int N : Ns) {
    for (int k = 0; k < reps; ++k) {
      std::string level = "N";  // (not "N" + std::string: GCC 12's -Wrestrict false positive)
      level += std::to_string(N);
      const fs::path path = study / level / "members" / std::to_string(k) / "run.json";
      json run = read_json(path);
      const double value = phi(N) * (1.0 + 1e-3 * (k - 0.5 * (reps - 1)));
      json& s = run["series"];
      const double t_end = s["t_over_T"].back().get<double>();
      for (std::size_t i = 0; i < s["t_over_T"].size(); ++i) {
        s["E_diss_over_dE"][i] = value * s["t_over_T"][i].get<double>() / t_end;
      }
      run["final"]["E_diss_over_dE"] = value;
      std::ofstream(path) << run.dump();
    }
  }
}

// The default study's pipeline (quick case, ensembles, observed order, convergence.json, the
// summary) with small levels whose members' results are replaced by synthetic ones,
// phi(N) = 0.5 + 2 / N^2: the study reuses the members and must observe p = 2 and the
// Richardson value 0.5. (The real order is the study's output and is never asserted.)
TEST_F(CliTest, SmallLevelsOfTheQuickStudyGiveAFiniteOrder) {
  const std::string args =
      "convergence --N 8,10,12 --reps 2 --periods 0.02 --threads 1 --no-report --out c";
  const Result first = run(args);
  ASSERT_EQ(first.code, 0) << first.err;
  make_synthetic(tmp_ / "c", {8, 10, 12}, 2, [](int N) { return 0.5 + 2.0 / (N * N); });
  const Result r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const json c = read_json(tmp_ / "c" / "convergence.json");
  EXPECT_EQ(c["case"]["name"], kQuickCase);
  for (const auto& level : c["levels"]) {
    EXPECT_TRUE(level["particles"].is_number());
    EXPECT_TRUE(level["max_abs_residual_over_dE"].is_number());
    EXPECT_GT(level["final_E_diss_over_dE"]["std"].get<double>(), 0.0);
  }
  const json& order = c["observed_order"];
  ASSERT_EQ(order["status"], "monotone") << order["reason"];
  EXPECT_NEAR(order["p"].get<double>(), 2.0, 1e-6);
  EXPECT_NEAR(c["richardson"]["value"].get<double>(), 0.5, 1e-6);
  EXPECT_TRUE(c["gci"]["fine"].is_number());
  EXPECT_EQ(c["observed_order_history"]["status"], "monotone");
  EXPECT_NEAR(c["observed_order_history"]["p"].get<double>(), 2.0, 1e-6);
  // the summary: a row per level, the order, the Richardson value and GCI, the report path
  for (const char* text : {"final E_diss/dE", "max |R|/dE", "observed order p = 2 (monotone",
                           "Richardson value of the final E_diss/dE = 0.5", "GCI fine = ",
                           "convergence.json: c/convergence.json"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  }
  for (int N : {8, 10, 12}) {
    const std::string row = "\n  " + std::string(N < 10 ? "     " : "    ") + std::to_string(N) + " ";
    EXPECT_NE(r.out.find(row), std::string::npos) << N << "\n" << r.out;
  }
  EXPECT_EQ(r.out.find("report: "), std::string::npos) << "--no-report wrote a report";
  EXPECT_FALSE(fs::exists(tmp_ / "c" / "report.html"));
}

// The report at the end of a study: written by default, skipped with --no-report, and a
// warning (not a failure) when matplotlib is missing.
TEST_F(CliTest, ConvergenceWritesTheReportUnlessTold) {
  const std::string args = "convergence hydrostatic --N 8,9,10 --reps 1 --periods 0.1 --threads 1";
  const Result skipped = run(args + " --no-report --out a");
  ASSERT_EQ(skipped.code, 0) << skipped.err;
  EXPECT_FALSE(fs::exists(tmp_ / "a" / "report.html"));
  EXPECT_NE(skipped.out.find("convergence.json: a/convergence.json"), std::string::npos)
      << skipped.out;

  std::ofstream(tmp_ / "no_mpl.py") << "import sys\nsys.exit(3)\n";
  const Result no_mpl = run(args + " --out b", "SLOSH_REPORT_SCRIPT=no_mpl.py ");
  EXPECT_EQ(no_mpl.code, 0) << no_mpl.err;
  EXPECT_TRUE(fs::exists(tmp_ / "b" / "convergence.json"));
  EXPECT_NE(no_mpl.err.find("warning: no report written"), std::string::npos) << no_mpl.err;
  EXPECT_NE(no_mpl.err.find("python3-matplotlib"), std::string::npos) << no_mpl.err;
  EXPECT_NE(no_mpl.err.find("slosh-study report b"), std::string::npos) << no_mpl.err;

  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "no matplotlib: the default report is not checked";
  }
  const Result made = run(args + " --out d", "MPLCONFIGDIR='" + tmp_.string() + "' ");
  ASSERT_EQ(made.code, 0) << made.err;
  EXPECT_TRUE(fs::exists(tmp_ / "d" / "report.html"));
  EXPECT_NE(made.out.find("report: d/report.html"), std::string::npos) << made.out;
}

// On a terminal the progress line covers the whole study (level, member, t/T, the study's
// ETA); with stderr not a terminal there is none.
TEST_F(CliTest, ProgressLineCoversTheStudyOnATerminal) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1)";
  const std::string args =
      "convergence hydrostatic --N 8,9,10 --reps 2 --periods 0.2 --threads 1 --no-report";
  // script(1) gives the command a terminal; its output (the terminal's) goes to tty.txt
  const std::string cmd = "cd '" + tmp_.string() + "' && script -qec \"'" + kExe + "' " + args +
                          " --out t\" /dev/null > tty.txt 2>&1 < /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(tmp_ / "tty.txt");
  const std::string tty = slurp(tmp_ / "tty.txt");
  for (const char* text : {"level 1/3  N = 8  member 1/2", "level 3/3  N = 10  member 2/2",
                           "t/T = ", "study ETA 0:"}) {
    EXPECT_NE(tty.find(text), std::string::npos) << text << "\n" << tty;
  }
  const Result piped = run(args + " --out p");
  ASSERT_EQ(piped.code, 0) << piped.err;
  EXPECT_EQ(piped.err.find("ETA"), std::string::npos) << piped.err;
}

TEST_F(CliTest, MpiEnsembleEqualsSerial) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  const std::string args = "ensemble hydrostatic --N 8 --reps 4 --periods 0.1 --threads 1 --quiet";
  ASSERT_EQ(run(args + " --out serial").code, 0);
  const Result m = run(args + " --out mpi", "mpirun --allow-run-as-root --oversubscribe -n 2 ");
  if (m.code != 0 && m.err.find("slosh-study") == std::string::npos) {
    GTEST_SKIP() << "mpirun cannot start processes here: " << m.err;
  }
  ASSERT_EQ(m.code, 0) << m.err;
  const json s = read_json(tmp_ / "serial" / "ensemble.json");
  const json p = read_json(tmp_ / "mpi" / "ensemble.json");
  EXPECT_EQ(p["mpi_ranks"], 2);
  EXPECT_EQ(statistics(p), statistics(s));
  for (int k = 0; k < 4; ++k) {
    const fs::path rel = fs::path("members") / std::to_string(k) / "run.json";
    EXPECT_EQ(read_json(tmp_ / "mpi" / rel)["series"], read_json(tmp_ / "serial" / rel)["series"])
        << k;
  }
}

}  // namespace
