// Tests of solver/motion.cpp: tank motion laws (CASES.md Test N.1, N.2; MODEL.md section 6).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "case.hpp"
#include "errors.hpp"
#include "motion.hpp"

namespace slosh {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------
// Helpers

// A fresh directory under the GoogleTest temp dir, removed with the fixture.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = ::testing::TempDir() + "slosh_motion_XXXXXX";
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << "mkdtemp failed for " << pattern;
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write_file(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out << text;
    return path;
  }
  std::filesystem::path dir_;
};

std::string g17(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

// Rows "t,y" of y = t^2 at t = 0, 0.1, ..., for building malformed files around.
std::string good_rows(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += g17(0.1 * i) + "," + g17(0.01 * i * i) + "\n";
  return s;
}

// Expects FileLaw(path) to throw InputError whose message starts with "path:line:" and
// contains `needle`.
void expect_file_error(const std::string& path, int line, const std::string& needle) {
  try {
    FileLaw law(path);
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    const std::string prefix = path + ":" + std::to_string(line) + ": ";
    EXPECT_EQ(msg.rfind(prefix, 0), 0u)
        << "message '" << msg << "' lacks prefix '" << prefix << "'";
    EXPECT_NE(msg.find(needle), std::string::npos)
        << "message '" << msg << "' lacks '" << needle << "'";
  }
}

// Classic RK4 step of the dry tank (F_slosh = 0): state (y, v), y' = v, v' = acceleration.
void rk4_step(const CoupledTank& tank, double dt, double& y, double& v) {
  auto f = [&](double yy, double vv) { return tank.acceleration(yy, vv, 0.0); };
  const double k1y = v, k1v = f(y, v);
  const double k2y = v + 0.5 * dt * k1v, k2v = f(y + 0.5 * dt * k1y, v + 0.5 * dt * k1v);
  const double k3y = v + 0.5 * dt * k2v, k3v = f(y + 0.5 * dt * k2y, v + 0.5 * dt * k2v);
  const double k4y = v + dt * k3v, k4v = f(y + dt * k3y, v + dt * k3v);
  y += dt / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
  v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
}

// ---------------------------------------------------------------------------------------
// DampedCosineLaw

TEST(MotionDampedCosine, InitialStateMatchesAnalyticValues) {
  const MotionParams p;  // CASES.md defaults: A = 0.057 m, f = 6.51 Hz, sigma = 0.9475 1/s
  const DampedCosineLaw law(p.A, p.f, p.sigma);
  const double omega = 2 * kPi * p.f;
  const TankKinematics k = law.at(0.0);
  EXPECT_DOUBLE_EQ(k.y, -p.A);
  EXPECT_DOUBLE_EQ(k.v, p.A * p.sigma);
  // Peak acceleration at t = 0: A (omega^2 - sigma^2), about 9.7 g (CASES.md).
  EXPECT_NEAR(k.a, p.A * (omega * omega - p.sigma * p.sigma), 1e-12 * p.A * omega * omega);
  EXPECT_NEAR(k.a / 9.81, 9.72, 0.01);
}

TEST(MotionDampedCosine, DerivativesMatchCentralFiniteDifferences) {
  const double A = 0.057, f = 6.51, sigma = 0.9475;
  const double omega = 2 * kPi * f, T = 1 / f;
  const DampedCosineLaw law(A, f, sigma);
  const double h = 1e-6;  // truncation ~ h^2 omega^2 / 6 ~ 3e-10 relative; round-off ~ 1e-10
  for (int i = 0; i <= 2000; ++i) {
    const double t = 25 * T * i / 2000.0 + 1e-3;
    const double env = A * std::exp(-sigma * t);  // scale of y; v ~ env omega; a ~ env omega^2
    const TankKinematics k = law.at(t), km = law.at(t - h), kp = law.at(t + h);
    EXPECT_NEAR(k.v, (kp.y - km.y) / (2 * h), 1e-6 * env * omega) << "t = " << t;
    EXPECT_NEAR(k.a, (kp.v - km.v) / (2 * h), 1e-6 * env * omega * omega) << "t = " << t;
  }
}

TEST(MotionDampedCosine, EnvelopeZerosAndUndampedLimit) {
  const double A = 0.05, f = 2.0, sigma = 0.5;
  const double T = 1 / f, omega = 2 * kPi * f;
  const DampedCosineLaw law(A, f, sigma);
  for (int n = 0; n < 10; ++n) {
    EXPECT_NEAR(law.at(n * T).y, -A * std::exp(-sigma * n * T), 1e-14);  // troughs of cos
    EXPECT_NEAR(law.at((n + 0.25) * T).y, 0.0, 1e-14);                   // zeros of cos
    EXPECT_NEAR(law.at((n + 0.5) * T).y, A * std::exp(-sigma * (n + 0.5) * T), 1e-14);
  }
  // sigma = 0: simple harmonic motion, a = -omega^2 y and energy v^2 + omega^2 y^2 constant.
  const DampedCosineLaw harmonic(A, f, 0.0);
  for (double t : {0.0, 0.013, 0.2, 0.77, 3.1}) {
    const TankKinematics k = harmonic.at(t);
    EXPECT_NEAR(k.a, -omega * omega * k.y, 1e-12 * omega * omega * A);
    EXPECT_NEAR(k.v * k.v + omega * omega * k.y * k.y, omega * omega * A * A, 1e-12);
  }
  EXPECT_EQ(law.t_end(), std::numeric_limits<double>::infinity());
}

TEST(MotionRestLaw, IsAtRestForever) {
  const RestLaw law;
  for (double t : {0.0, 1.0, 1e6}) {
    const TankKinematics k = law.at(t);
    EXPECT_EQ(k.y, 0.0);
    EXPECT_EQ(k.v, 0.0);
    EXPECT_EQ(k.a, 0.0);
  }
  EXPECT_EQ(law.t_end(), std::numeric_limits<double>::infinity());
}

// ---------------------------------------------------------------------------------------
// make_motion_law

class MotionFactory : public TempDirTest {};

TEST_F(MotionFactory, BuildsEachForcedLawAndRefusesCoupled) {
  MotionParams p;
  p.law = MotionLawKind::DampedCosine;
  p.A = 0.03;
  p.f = 4;
  p.sigma = 0.2;
  const auto cosine = make_motion_law(p);
  const DampedCosineLaw reference(0.03, 4, 0.2);
  EXPECT_EQ(cosine->at(0.37).y, reference.at(0.37).y);
  EXPECT_EQ(cosine->at(0.37).a, reference.at(0.37).a);

  p.law = MotionLawKind::None;
  const auto rest = make_motion_law(p);
  EXPECT_EQ(rest->at(0.5).y, 0.0);
  EXPECT_EQ(rest->at(0.5).a, 0.0);

  p.law = MotionLawKind::File;
  p.file = write_file("law.csv", "t,y\n" + good_rows(6));
  const auto file = make_motion_law(p);
  EXPECT_DOUBLE_EQ(file->t_end(), 0.5);
  EXPECT_NEAR(file->at(0.3).y, 0.09, 1e-15);

  p.law = MotionLawKind::Coupled;
  EXPECT_THROW(make_motion_law(p), std::logic_error);
}

// ---------------------------------------------------------------------------------------
// FileLaw

class MotionFileLaw : public TempDirTest {};

TEST_F(MotionFileLaw, ReproducesSampledCosineAndItsDerivatives) {
  // y = cos(2 pi t), 200 samples per period over 3 periods.
  std::string text = "t,y\n";
  const int n = 600;
  for (int i = 0; i <= n; ++i) {
    const double t = i / 200.0;
    text += g17(t) + "," + g17(std::cos(2 * kPi * t)) + "\n";
  }
  const FileLaw law(write_file("cosine.csv", text));
  EXPECT_EQ(law.t_begin(), 0.0);
  EXPECT_EQ(law.t_end(), 3.0);
  const double w = 2 * kPi;
  // Middle period, off the nodes; the natural end conditions (y'' = 0 at both ends) spoil
  // the first and last few intervals only.
  double max_err_a = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 1.0 + i / 1000.0 + (i < 1000 ? 3.7e-4 : 0.0);
    const TankKinematics k = law.at(t);
    EXPECT_NEAR(k.y, std::cos(w * t), 1e-6) << "t = " << t;
    EXPECT_NEAR(k.v, -w * std::sin(w * t), 5e-3 * w) << "t = " << t;
    EXPECT_NEAR(k.a, -w * w * std::cos(w * t), 5e-3 * w * w) << "t = " << t;
    max_err_a = std::fmax(max_err_a, std::fabs(k.a + w * w * std::cos(w * t)));
  }
  // O(h^2) accuracy of the spline's y'': far better than the 0.5 % asked for.
  EXPECT_LT(max_err_a, 5e-4 * w * w);
  // Natural spline: y'' vanishes at both ends (documented end condition).
  EXPECT_NEAR(law.at(0.0).a, 0.0, 1e-9);
  EXPECT_NEAR(law.at(3.0).a, 0.0, 1e-9);
  // Exact at the nodes.
  EXPECT_NEAR(law.at(0.0).y, 1.0, 1e-15);
  EXPECT_NEAR(law.at(1.5).y, -1.0, 1e-15);
}

TEST_F(MotionFileLaw, AcceptsAnyColumnOrderWhitespaceCrlfAndTrailingBlankLines) {
  // v without a, and an unknown column w, hold nonsense: they must be ignored (the spline of y
  // gives v and a).
  std::string text = " w , y,t ,\tv \r\n";
  for (int i = 0; i < 8; ++i) {
    const double t = 0.25 * i;
    text += " 123.0 ,\t" + g17(3 * t + 1) + " , " + g17(t) + " , -7 \r\n";
  }
  text += "\n  \r\n\t\n";
  const FileLaw law(write_file("reordered.csv", text));
  EXPECT_EQ(law.t_begin(), 0.0);
  EXPECT_EQ(law.t_end(), 1.75);
  // A straight line is reproduced exactly by the natural cubic spline.
  for (double t : {0.0, 0.1, 0.9, 1.75}) {
    const TankKinematics k = law.at(t);
    EXPECT_NEAR(k.y, 3 * t + 1, 1e-12);
    EXPECT_NEAR(k.v, 3.0, 1e-12);
    EXPECT_NEAR(k.a, 0.0, 1e-12);
  }
}

TEST_F(MotionFileLaw, UsesRecordedVelocityAndAccelerationWithQuinticHermite) {
  // A damped cosine sampled at only 40 points per period, with its exact v and a: the law
  // reproduces the nodes exactly (a(0) = A (omega^2 - sigma^2), which a natural spline would
  // force to 0) and stays within 1e-3 of the acceleration amplitude between the nodes.
  const DampedCosineLaw exact(0.057, 6.51, 0.9475);
  const double T = 1.0 / 6.51;
  std::string text = "t,y,v,a\n";
  for (int i = 0; i <= 120; ++i) {
    const double t = i * T / 40;
    const TankKinematics k = exact.at(t);
    text += g17(t) + "," + g17(k.y) + "," + g17(k.v) + "," + g17(k.a) + "\n";
  }
  const FileLaw law(write_file("hermite.csv", text));
  const double a_amp = 0.057 * std::pow(2 * std::acos(-1.0) * 6.51, 2);
  EXPECT_NEAR(law.at(0.0).a, exact.at(0.0).a, 1e-9 * a_amp);
  for (int i = 0; i <= 600; ++i) {
    const double t = i * 3 * T / 600;
    const TankKinematics k = law.at(t), e = exact.at(t);
    ASSERT_NEAR(k.y, e.y, 1e-6 * 0.057) << "t = " << t;
    ASSERT_NEAR(k.a, e.a, 1e-3 * a_amp) << "t = " << t;
  }
}

TEST_F(MotionFileLaw, RejectsNonNumericCell) {
  const std::string path = write_file("nonnumeric.csv", "t,y\n0,0\n0.1,0.01\n0.2,abc\n0.3,0.09\n");
  expect_file_error(path, 4, "column 'y'");
  expect_file_error(write_file("trailing.csv", "t,y\n0,0\n0.1x,0.01\n0.2,0\n0.3,0\n"), 3,
                    "column 't'");
  expect_file_error(write_file("empty_cell.csv", "t,y\n0,0\n0.1,\n0.2,0\n0.3,0\n"), 3,
                    "empty cell");
}

TEST_F(MotionFileLaw, RejectsDecreasingTime) {
  const std::string path =
      write_file("decreasing.csv", "t,y\n0,0\n0.1,0\n0.2,0\n0.15,0\n0.3,0\n0.4,0\n");
  expect_file_error(path, 5, "strictly increasing");
}

TEST_F(MotionFileLaw, RejectsDuplicateTime) {
  const std::string path =
      write_file("duplicate.csv", "t,y\n0,0\n0.1,0\n0.2,0\n0.3,0\n0.3,1\n0.4,0\n");
  expect_file_error(path, 6, "strictly increasing");
}

TEST_F(MotionFileLaw, RejectsMissingColumns) {
  expect_file_error(write_file("no_y.csv", "t,v,a\n" + std::string("0,0,0\n1,0,0\n2,0,0\n3,0,0\n")),
                    1, "missing column 'y'");
  expect_file_error(write_file("no_t.csv", "time,y\n" + good_rows(5)), 1, "missing column 't'");
  expect_file_error(write_file("dup_col.csv", "t,y,y\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n"), 1,
                    "duplicate column 'y'");
  expect_file_error(write_file("empty.csv", ""), 1, "header");
  // carriage returns alone end no line: the whole file would read as one header
  expect_file_error(write_file("cr_only.csv", "t,y\r0,0\r1,0\r2,0\r3,0\r"), 1,
                    "carriage returns without line feeds");
}

TEST_F(MotionFileLaw, RejectsTooFewRows) {
  // Header + 3 data rows: reported at the last data row (line 4), trailing blanks ignored.
  expect_file_error(write_file("few.csv", "t,y\n" + good_rows(3) + "\n\n"), 4, "at least 4");
  expect_file_error(write_file("header_only.csv", "t,y\n"), 1, "only 0 data rows");
}

TEST_F(MotionFileLaw, RejectsNonFiniteValues) {
  expect_file_error(write_file("nan.csv", "t,y\n0,0\n0.1,0\n0.2,nan\n0.3,0\n0.4,0\n"), 4,
                    "not a finite number");
  expect_file_error(write_file("inf.csv", "t,y\n0,0\n0.1,0\n0.2,0\n-inf,0\n0.4,0\n"), 5,
                    "column 't'");
  expect_file_error(write_file("NaN_v.csv", "t,y,v\n0,0,0\n0.1,0,NaN\n0.2,0,0\n0.3,0,0\n"), 3,
                    "column 'v'");
  expect_file_error(write_file("huge.csv", "t,y\n0,0\n0.1,1e999\n0.2,0\n0.3,0\n"), 3,
                    "out of the range");
}

TEST_F(MotionFileLaw, RejectsWrongCellCount) {
  expect_file_error(write_file("short.csv", "t,y,v\n0,0,0\n0.1,0,0\n0.2,0\n0.3,0,0\n0.4,0,0\n"), 4,
                    "expected 3 cells");
  expect_file_error(write_file("long.csv", "t,y\n0,0\n0.1,0,5\n0.2,0\n0.3,0\n"), 3,
                    "expected 2 cells");
}

TEST_F(MotionFileLaw, RejectsBlankLineInsideTheData) {
  expect_file_error(write_file("gap.csv", "t,y\n0,0\n0.1,0\n\n0.2,0\n0.3,0\n0.4,0\n"), 4,
                    "blank line");
}

TEST_F(MotionFileLaw, RejectsMissingFile) {
  const std::string path = (dir_ / "does_not_exist.csv").string();
  try {
    FileLaw law(path);
    ADD_FAILURE() << "no InputError for a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
  }
}

TEST_F(MotionFileLaw, RefusesToExtrapolate) {
  const std::string path = write_file("span.csv", "t,y\n1,0\n2,1\n3,4\n4,9\n5,16\n");
  const FileLaw law(path);
  EXPECT_EQ(law.t_begin(), 1.0);
  EXPECT_EQ(law.t_end(), 5.0);
  for (double t : {0.999, 5.001, -1.0, 1e9, std::nan("")}) {
    try {
      (void)law.at(t);
      ADD_FAILURE() << "no InputError at t = " << t;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find("no extrapolation"), std::string::npos) << msg;
      EXPECT_NE(msg.find("[1, 5]"), std::string::npos) << msg;
    }
  }
  // Within 1e-12 of the span (4 s) of the ends: accepted and clamped to the end node.
  EXPECT_EQ(law.at(1.0 - 1e-12).y, law.at(1.0).y);
  EXPECT_EQ(law.at(5.0 + 1e-12).y, law.at(5.0).y);
  EXPECT_NEAR(law.at(5.0).y, 16.0, 1e-13);
  EXPECT_THROW((void)law.at(5.0 + 1e-10), InputError);
}

TEST_F(MotionFileLaw, ConcurrentEvaluationGivesSerialResults) {
  std::string text = "t,y\n";
  for (int i = 0; i <= 400; ++i) text += g17(0.01 * i) + "," + g17(std::sin(0.01 * i)) + "\n";
  const FileLaw law(write_file("threads.csv", text));
  constexpr int kPoints = 20000;
  auto time_of = [](int i) { return 4.0 * i / kPoints; };
  std::vector<double> serial(kPoints);
  for (int i = 0; i < kPoints; ++i) serial[i] = law.at(time_of(i)).a;
  std::array<int, 4> mismatches{};
  std::vector<std::thread> threads;
  for (int w = 0; w < 4; ++w) {
    threads.emplace_back([&, w] {
      // Each worker walks the points in a different order.
      for (int j = 0; j < kPoints; ++j) {
        const int i = (w % 2 == 0) ? (j * 7919 + w) % kPoints : kPoints - 1 - j;
        if (law.at(time_of(i)).a != serial[i]) ++mismatches[w];
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int w = 0; w < 4; ++w) EXPECT_EQ(mismatches[w], 0) << "worker " << w;
}

// ---------------------------------------------------------------------------------------
// write_tank_motion_csv

class MotionTankCsv : public TempDirTest {};

TEST_F(MotionTankCsv, RoundTripThroughFileLaw) {
  std::vector<double> t, y, v, a;
  for (int i = 0; i < 50; ++i) {
    const double ti = 0.1 * i + 1e-3 * std::sin(1.3 * i);  // non-uniform, awkward decimals
    t.push_back(ti);
    y.push_back(-0.057 * std::exp(-0.9 * ti) * std::cos(40.9 * ti) + 1e-17 * i);
    v.push_back(1.0 / 3.0 + i);
    a.push_back(-2.0 / 7.0 * i);
  }
  const std::string path = (dir_ / "tank_motion.csv").string();
  write_tank_motion_csv(path, t, y, v, a);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  // Header and full precision: every printed value reads back bit for bit.
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "t,y,v,a");
  for (std::size_t i = 0; i < t.size(); ++i) {
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream row(line);
    std::array<double, 4> got{};
    char comma = 0;
    row >> got[0] >> comma >> got[1] >> comma >> got[2] >> comma >> got[3];
    EXPECT_EQ(got[0], t[i]);
    EXPECT_EQ(got[1], y[i]);
    EXPECT_EQ(got[2], v[i]);
    EXPECT_EQ(got[3], a[i]);
  }
  EXPECT_FALSE(std::getline(in, line));

  const FileLaw law(path);
  EXPECT_EQ(law.t_begin(), t.front());
  EXPECT_EQ(law.t_end(), t.back());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(law.at(t[i]).y, y[i], 1e-12);
}

TEST_F(MotionTankCsv, OverwritesAnExistingFile) {
  const std::string path = write_file("old.csv", "stale content\n");
  write_tank_motion_csv(path, {0, 1, 2, 3}, {0, 1, 4, 9}, {0, 0, 0, 0}, {0, 0, 0, 0});
  const FileLaw law(path);
  EXPECT_NEAR(law.at(2.0).y, 4.0, 1e-14);
}

TEST_F(MotionTankCsv, RejectsUnequalLengthsAndUnwritablePaths) {
  const std::string path = (dir_ / "x.csv").string();
  EXPECT_THROW(write_tank_motion_csv(path, {0, 1}, {0, 1}, {0}, {0, 1}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
  const std::string bad = (dir_ / "no_such_dir" / "x.csv").string();
  try {
    write_tank_motion_csv(bad, {0}, {0}, {0}, {0});
    ADD_FAILURE() << "no InputError for " << bad;
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad + ": cannot write", 0), 0u) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// CoupledTank (paper eq. 10)

TEST(MotionCoupledTank, CopiesParametersAndRejectsDegenerateOnes) {
  MotionParams p;
  p.m_s = 1.5;
  p.K = 200;
  p.B0 = 0.1;
  p.B1 = 0.7;
  p.sign_eps = 2e-3;
  const CoupledTank tank(p);
  EXPECT_EQ(tank.m_s, 1.5);
  EXPECT_EQ(tank.K, 200.0);
  EXPECT_EQ(tank.B0, 0.1);
  EXPECT_EQ(tank.B1, 0.7);
  EXPECT_EQ(tank.sign_eps, 2e-3);
  p.m_s = 0;
  EXPECT_THROW(CoupledTank{p}, InputError);
  p.m_s = 1;
  p.sign_eps = 0;
  EXPECT_THROW(CoupledTank{p}, InputError);
}

TEST(MotionCoupledTank, SpringAndSloshForceWithoutFriction) {
  MotionParams p;
  p.B0 = 0;
  p.B1 = 0;
  const CoupledTank tank(p);
  for (double y : {-0.057, -0.01, 0.0, 0.03}) {
    for (double v : {-2.0, 0.0, 1.5}) {
      EXPECT_DOUBLE_EQ(tank.acceleration(y, v, 0.0), -p.K * y / p.m_s);
      EXPECT_DOUBLE_EQ(tank.acceleration(y, v, 3.2), (3.2 - p.K * y) / p.m_s);
    }
  }
  EXPECT_DOUBLE_EQ(tank.spring_energy(0.02), 0.5 * p.K * 0.0004);
  EXPECT_DOUBLE_EQ(tank.kinetic_energy(2.0), 0.5 * p.m_s * 4.0);
}

TEST(MotionCoupledTank, FrictionIsOddOpposesMotionAndIsRegularisedByTanh) {
  const MotionParams p;  // B0 = 0.38 N, B1 = 1.73 kg/s, sign_eps = 1e-3 m/s
  const CoupledTank tank(p);
  EXPECT_EQ(tank.friction(0.0), 0.0);
  for (double v : {1e-6, 1e-4, 1e-3, 0.05, 2.3}) {
    EXPECT_EQ(tank.friction(-v), -tank.friction(v)) << "v = " << v;
    EXPECT_GT(tank.friction(v), 0.0);
    EXPECT_GT(tank.friction_power(v), 0.0);
    EXPECT_GT(tank.friction_power(-v), 0.0);
  }
  // Past a few sign_eps the Coulomb part is B0 to within B0 (1 - tanh 10) ~ 8e-9 B0.
  const double v10 = 10 * p.sign_eps;
  EXPECT_NEAR(tank.friction(v10), p.B0 + p.B1 * v10, 1e-6 * p.B0);
  EXPECT_NEAR(tank.friction(2.0), p.B0 + p.B1 * 2.0, 1e-12);
  // Well inside: linear with slope B0 / sign_eps + B1 (smooth for the RK stages).
  const double v_small = 1e-3 * p.sign_eps;
  EXPECT_NEAR(tank.friction(v_small) / v_small, p.B0 / p.sign_eps + p.B1, 1e-6 * p.B0 / p.sign_eps);
  // The friction term enters eq. (10) with a minus sign.
  EXPECT_DOUBLE_EQ(tank.acceleration(0.0, 0.5, 0.0), -tank.friction(0.5) / p.m_s);
}

TEST(MotionCoupledTank, ViscousDryOscillatorMatchesExactSolution) {
  MotionParams p;  // m_s = 2.403 kg, K = 4321.62 N/m, B1 = 1.73 kg/s
  p.B0 = 0;
  const CoupledTank tank(p);
  const double w0 = std::sqrt(p.K / p.m_s);
  const double gamma = p.B1 / (2 * p.m_s);  // decay rate of the envelope
  const double wd = std::sqrt(w0 * w0 - gamma * gamma);
  const double y0 = -0.057, v0 = 0;
  auto exact_y = [&](double t) {
    return std::exp(-gamma * t) *
           (y0 * std::cos(wd * t) + (v0 + gamma * y0) / wd * std::sin(wd * t));
  };
  const double T = 2 * kPi / wd;
  const int steps_per_period = 2000;
  const double dt = T / steps_per_period;
  double y = y0, v = v0, max_err = 0;
  for (int n = 1; n <= 10 * steps_per_period; ++n) {
    rk4_step(tank, dt, y, v);
    max_err = std::fmax(max_err, std::fabs(y - exact_y(n * dt)));
  }
  EXPECT_LT(max_err, 1e-6 * std::fabs(y0));
  // The damping is real: after 10 periods the amplitude is e^(-gamma 10 T) ~ 0.59 of y0.
  EXPECT_NEAR(y / y0, std::exp(-gamma * 10 * T), 1e-6);
}

TEST(MotionCoupledTank, CoulombDryOscillatorLosesFourB0OverKPerCycle) {
  MotionParams p;  // m_s = 2.403 kg, K = 4321.62 N/m, B0 = 0.38 N
  p.B1 = 0;
  p.sign_eps = 1e-5;
  const CoupledTank tank(p);
  const double w0 = std::sqrt(p.K / p.m_s), T = 2 * kPi / w0;
  const double drop = 4 * p.B0 / p.K;  // amplitude lost per cycle, m
  const int steps_per_period = 20000;  // dt * B0 / (m_s sign_eps) ~ 0.1: RK4 well inside stability
  const double dt = T / steps_per_period;
  double y = -0.057, v = 0;
  std::vector<double> maxima;
  for (int n = 0; n < 11 * steps_per_period; ++n) {
    const double y_old = y, v_old = v;
    rk4_step(tank, dt, y, v);
    // A maximum of y lies in this step; the samples miss it by at most v^2 / (2 |a|), with
    // |v| <= |a| dt: ~3e-9 m, 1e-5 of the drop.
    if (v_old > 0 && v <= 0) maxima.push_back(std::fmax(y_old, y));
  }
  ASSERT_GE(maxima.size(), 10u);
  // The first maximum comes half a cycle after y = -A: lost 2 B0 / K.
  EXPECT_NEAR(maxima[0], 0.057 - drop / 2, 0.01 * drop / 2);
  for (std::size_t i = 1; i < maxima.size(); ++i) {
    EXPECT_NEAR(maxima[i - 1] - maxima[i], drop, 0.01 * drop) << "cycle " << i;
  }
}

}  // namespace
}  // namespace slosh
