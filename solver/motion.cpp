// Tank motion laws (CASES.md Test N.1 and N.2; MODEL.md section 6).
#include "motion.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_spline.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "atomic_file.hpp"
#include "errors.hpp"

namespace slosh {

namespace {

// Relative tolerance (of the recorded span) within which FileLaw::at() accepts a time just
// outside [t_begin, t_end] and clamps it to the end.
constexpr double kSpanTolerance = 1e-12;
// The cubic spline is well posed with 3 nodes; we ask for a little more than that.
constexpr std::size_t kMinDataRows = 4;

// Shortest decimal text that reads back to the same double (locale-independent).
std::string format_double(double x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), x);
  return std::string(buf, res.ptr);
}

// The same digits as printf("%.17g"), without depending on the C locale.
std::string format_double_17g(double x) {
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::general, 17);
  return std::string(buf, res.ptr);
}

std::string_view trim(std::string_view s) {
  constexpr std::string_view kSpace = " \t\r\n\v\f";
  const auto first = s.find_first_not_of(kSpace);
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(kSpace);
  return s.substr(first, last - first + 1);
}

// Splits a CSV line at commas (no quoting: the format holds numbers only); cells trimmed.
std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(trim(line.substr(start)));
      return cells;
    }
    cells.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

enum class CellStatus { Ok, Empty, NotANumber, OutOfRange, NotFinite };

// Parses a whole cell as a double; one leading '+' is accepted.
CellStatus parse_cell(std::string_view cell, double& value) {
  if (cell.empty()) return CellStatus::Empty;
  std::string_view body = cell;
  if (body.size() > 1 && body.front() == '+' && body[1] != '-' && body[1] != '+') {
    body.remove_prefix(1);
  }
  const auto res = std::from_chars(body.data(), body.data() + body.size(), value);
  if (res.ec == std::errc::result_out_of_range) return CellStatus::OutOfRange;
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) {
    return CellStatus::NotANumber;
  }
  if (!std::isfinite(value)) return CellStatus::NotFinite;
  return CellStatus::Ok;
}

[[noreturn]] void fail_at(const std::string& path, std::size_t line, const std::string& what) {
  throw InputError(path + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

// ---------------------------------------------------------------------------------------
// MotionLaw

double MotionLaw::t_end() const { return std::numeric_limits<double>::infinity(); }

// ---------------------------------------------------------------------------------------
// DampedCosineLaw: y = -A e^(-sigma t) cos(omega t), omega = 2 pi f (CASES.md Test N.1).

DampedCosineLaw::DampedCosineLaw(double A, double f, double sigma)
    : A_(A), omega_(2 * std::numbers::pi * f), sigma_(sigma) {}

TankKinematics DampedCosineLaw::at(double t) const {
  const double env = A_ * std::exp(-sigma_ * t);  // A e^(-sigma t)
  const double c = std::cos(omega_ * t);
  const double s = std::sin(omega_ * t);
  TankKinematics k;
  k.y = -env * c;
  // dy/dt = A e^(-sigma t) (sigma cos + omega sin)
  k.v = env * (sigma_ * c + omega_ * s);
  // d2y/dt2 = A e^(-sigma t) ((omega^2 - sigma^2) cos - 2 sigma omega sin)
  k.a = env * ((omega_ * omega_ - sigma_ * sigma_) * c - 2 * sigma_ * omega_ * s);
  return k;
}

// ---------------------------------------------------------------------------------------
// FileLaw: a recorded y(t), interpolated by a natural cubic spline (MODEL.md section 6).

struct FileLaw::Impl {
  std::string path;
  double t_begin = 0, t_end = 0;
  gsl_spline* spline = nullptr;  // owns copies of the nodes; read-only after construction
  // with v and a columns: quintic Hermite interpolation through (y, v, a) at the nodes
  std::vector<double> t, y, v, a;
  bool hermite = false;
  TankKinematics hermite_at(double tc) const;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() { gsl_spline_free(spline); }  // gsl_spline_free(nullptr) is a no-op
};

FileLaw::FileLaw(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": the motion file is not a regular file");
  }
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the motion file");

  // Header (line 1): column names in any order; t and y required.
  std::string line;
  if (!std::getline(in, line)) fail_at(path, 1, "empty file, expected a header row 't,y[,v,a]'");
  std::string_view header = line;
  if (header.starts_with("\xEF\xBB\xBF")) header.remove_prefix(3);  // UTF-8 byte-order mark
  if (const auto cr = header.find('\r'); cr != header.npos && cr + 1 < header.size()) {
    fail_at(path, 1, "carriage returns without line feeds (classic Mac line endings); save the "
                     "file with LF or CRLF line endings");
  }
  std::vector<std::string> names;  // copies: `line` is reused for the data rows
  for (const std::string_view name : split_cells(header)) names.emplace_back(name);
  std::size_t col_t = names.size(), col_y = names.size();
  std::size_t col_v = names.size(), col_a = names.size();
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (names[j].empty()) {
      fail_at(path, 1, "empty column name in the header (column " + std::to_string(j + 1) + ")");
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (names[k] == names[j]) fail_at(path, 1, "duplicate column '" + names[j] + "'");
    }
    if (names[j] == "t") col_t = j;
    if (names[j] == "y") col_y = j;
    if (names[j] == "v") col_v = j;
    if (names[j] == "a") col_a = j;
  }
  const bool hermite = col_v < names.size() && col_a < names.size();
  if (col_t == names.size()) fail_at(path, 1, "missing column 't' in the header");
  if (col_y == names.size()) fail_at(path, 1, "missing column 'y' in the header");

  // Data rows. Every cell must be a finite number (unknown columns included, though only t, y
  // and, when both are present, v and a are used). Blank lines may only trail the data.
  std::vector<double> t, y, v, a;
  std::size_t line_no = 1, last_data_line = 1, first_blank_line = 0;
  std::vector<double> row(names.size());
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = trim(line);
    if (text.empty()) {
      if (first_blank_line == 0) first_blank_line = line_no;
      continue;
    }
    if (first_blank_line != 0) {
      fail_at(path, first_blank_line,
              "blank line inside the data (only trailing ones are allowed)");
    }
    const auto cells = split_cells(text);
    if (cells.size() != names.size()) {
      fail_at(path, line_no,
              "expected " + std::to_string(names.size()) + " cells as in the header, got " +
                  std::to_string(cells.size()));
    }
    for (std::size_t j = 0; j < cells.size(); ++j) {
      const CellStatus status = parse_cell(cells[j], row[j]);
      if (status == CellStatus::Ok) continue;
      // built with += : GCC 12 gives a false -Wrestrict for "literal" + std::string&&
      std::string what = "column '";
      what += names[j];
      what += "': ";
      std::string cell = "'";
      cell += cells[j];
      cell += "'";
      switch (status) {
        case CellStatus::Empty:
          fail_at(path, line_no, what + "empty cell");
        case CellStatus::NotANumber:
          fail_at(path, line_no, what + cell + " is not a number");
        case CellStatus::OutOfRange:
          fail_at(path, line_no, what + cell + " is out of the range of a double");
        case CellStatus::NotFinite:
        case CellStatus::Ok:
          fail_at(path, line_no, what + cell + " is not a finite number (NaN or inf)");
      }
    }
    if (!t.empty() && !(row[col_t] > t.back())) {
      fail_at(path, line_no,
              "time not strictly increasing: t = " + format_double(row[col_t]) + " after t = " +
                  format_double(t.back()) + " on line " + std::to_string(last_data_line));
    }
    t.push_back(row[col_t]);
    y.push_back(row[col_y]);
    if (hermite) {
      v.push_back(row[col_v]);
      a.push_back(row[col_a]);
    }
    last_data_line = line_no;
  }
  if (in.bad()) fail_at(path, line_no, "read error");
  if (t.size() < kMinDataRows) {
    fail_at(path, last_data_line,
            "only " + std::to_string(t.size()) + " data rows, at least " +
                std::to_string(kMinDataRows) + " are needed for the cubic spline");
  }

  if (hermite) {
    impl_->t_begin = t.front();
    impl_->t_end = t.back();
    impl_->t = std::move(t);
    impl_->y = std::move(y);
    impl_->v = std::move(v);
    impl_->a = std::move(a);
    impl_->hermite = true;
    return;
  }
  // Natural cubic spline of y(t); gsl_spline_init copies the nodes. The nodes were checked
  // above (strictly increasing, enough of them), so GSL's error handler is never reached.
  impl_->spline = gsl_spline_alloc(gsl_interp_cspline, t.size());
  if (impl_->spline == nullptr) throw std::bad_alloc();
  if (gsl_spline_init(impl_->spline, t.data(), y.data(), t.size()) != GSL_SUCCESS) {
    throw InputError(path + ": GSL could not build the cubic spline");
  }
  impl_->t_begin = t.front();
  impl_->t_end = t.back();
}

FileLaw::~FileLaw() = default;

// Quintic Hermite interpolation on [t0, t1] matching y, v and a at both ends: C2, and exact
// for the recorded kinematics (a coupled run's tank_motion.csv reads back with its own
// accelerations, where a natural spline would force a = 0 at the ends).
TankKinematics FileLaw::Impl::hermite_at(double tc) const {
  std::size_t k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), tc) - t.begin());
  k = std::clamp<std::size_t>(k, 1, t.size() - 1) - 1;
  const double h = t[k + 1] - t[k], s = (tc - t[k]) / h;
  const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
  const double c[6] = {y[k], h * v[k], h * h * a[k], h * h * a[k + 1], h * v[k + 1], y[k + 1]};
  const double H[6] = {1 - 10 * s3 + 15 * s4 - 6 * s5,      s - 6 * s3 + 8 * s4 - 3 * s5,
                       0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, 0.5 * s3 - s4 + 0.5 * s5,
                       -4 * s3 + 7 * s4 - 3 * s5,            10 * s3 - 15 * s4 + 6 * s5};
  const double dH[6] = {-30 * s2 + 60 * s3 - 30 * s4,  1 - 18 * s2 + 32 * s3 - 15 * s4,
                        s - 4.5 * s2 + 6 * s3 - 2.5 * s4, 1.5 * s2 - 4 * s3 + 2.5 * s4,
                        -12 * s2 + 28 * s3 - 15 * s4,   30 * s2 - 60 * s3 + 30 * s4};
  const double d2H[6] = {-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
                         1 - 9 * s + 18 * s2 - 10 * s3, 3 * s - 12 * s2 + 10 * s3,
                         -24 * s + 84 * s2 - 60 * s3,   60 * s - 180 * s2 + 120 * s3};
  TankKinematics out;
  for (int q = 0; q < 6; ++q) {
    out.y += c[q] * H[q];
    out.v += c[q] * dH[q];
    out.a += c[q] * d2H[q];
  }
  out.v /= h;
  out.a /= h * h;
  return out;
}

TankKinematics FileLaw::at(double t) const {
  const double lo = impl_->t_begin, hi = impl_->t_end;
  const double tol = kSpanTolerance * (hi - lo);
  if (!(t >= lo - tol && t <= hi + tol)) {
    throw InputError(impl_->path + ": t = " + format_double(t) +
                     " s is outside the recorded span [" + format_double(lo) + ", " +
                     format_double(hi) + "] s (no extrapolation)");
  }
  // GSL reports (and by default aborts on) an x even one ulp outside the nodes: clamp.
  const double tc = std::fmin(std::fmax(t, lo), hi);
  // A null accelerator makes each evaluation a binary search with no shared mutable state,
  // so at() is const and thread-safe.
  if (impl_->hermite) return impl_->hermite_at(tc);
  TankKinematics k;
  k.y = gsl_spline_eval(impl_->spline, tc, nullptr);
  k.v = gsl_spline_eval_deriv(impl_->spline, tc, nullptr);
  k.a = gsl_spline_eval_deriv2(impl_->spline, tc, nullptr);
  return k;
}

double FileLaw::t_end() const { return impl_->t_end; }

double FileLaw::t_begin() const { return impl_->t_begin; }

// ---------------------------------------------------------------------------------------

std::unique_ptr<MotionLaw> make_motion_law(const MotionParams& p) {
  switch (p.law) {
    case MotionLawKind::DampedCosine:
      return std::make_unique<DampedCosineLaw>(p.A, p.f, p.sigma);
    case MotionLawKind::File:
      return std::make_unique<FileLaw>(p.file);
    case MotionLawKind::None:
      return std::make_unique<RestLaw>();
    case MotionLawKind::Coupled:
      throw std::logic_error(
          "make_motion_law: the coupled law has no prescribed motion; the solver integrates "
          "it (CoupledTank)");
  }
  throw std::logic_error("make_motion_law: unknown MotionLawKind");
}

// ---------------------------------------------------------------------------------------
// CoupledTank: paper eq. (10), m_s y'' = F_slosh - B0 sign(y') - B1 y' - K y.

CoupledTank::CoupledTank(const MotionParams& p)
    : m_s(p.m_s), K(p.K), B0(p.B0), B1(p.B1), sign_eps(p.sign_eps) {
  if (!(m_s > 0)) throw InputError("motion.m_s: must be > 0, got " + format_double(m_s));
  if (!(sign_eps > 0)) {
    throw InputError("motion.sign_eps: must be > 0, got " + format_double(sign_eps));
  }
}

double CoupledTank::friction(double v) const {
  // Coulomb term with sign(v) ~ tanh(v / sign_eps), plus the viscous term (eq. 10).
  return B0 * std::tanh(v / sign_eps) + B1 * v;
}

double CoupledTank::acceleration(double y, double v, double F_slosh) const {
  return (F_slosh - friction(v) - K * y) / m_s;  // eq. (10) solved for y''
}

// ---------------------------------------------------------------------------------------

void write_tank_motion_csv(const std::string& path, const std::vector<double>& t,
                           const std::vector<double>& y, const std::vector<double>& v,
                           const std::vector<double>& a) {
  if (y.size() != t.size() || v.size() != t.size() || a.size() != t.size()) {
    throw std::invalid_argument("write_tank_motion_csv: t, y, v, a differ in length (" +
                                std::to_string(t.size()) + ", " + std::to_string(y.size()) + ", " +
                                std::to_string(v.size()) + ", " + std::to_string(a.size()) + ")");
  }
  std::string csv = "t,y,v,a\n";
  for (std::size_t i = 0; i < t.size(); ++i) {
    csv += format_double_17g(t[i]);
    csv += ',';
    csv += format_double_17g(y[i]);
    csv += ',';
    csv += format_double_17g(v[i]);
    csv += ',';
    csv += format_double_17g(a[i]);
    csv += '\n';
  }
  write_text_atomic(path, csv);
}

}  // namespace slosh
