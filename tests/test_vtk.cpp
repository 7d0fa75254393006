// VTK writer: a snapshot is parsed back (a small hand-written XML scan), every DataArray
// is base64-decoded (UInt32 header, then data) and compared bit-exactly; the .pvd lists
// the files with their times.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "case_io.hpp"
#include "errors.hpp"
#include "simulation.hpp"
#include "vtk.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Independent base64 decoder of one '='-padded chunk sequence.
std::vector<unsigned char> b64decode(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  if (s.size() % 4 != 0) throw std::runtime_error("base64 length not a multiple of 4");
  std::vector<unsigned char> out;
  for (std::size_t i = 0; i < s.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      if (s[i + k] == '=') {
        v[k] = 0;
        ++pad;
      } else {
        v[k] = val(s[i + k]);
        if (v[k] < 0 || pad > 0) throw std::runtime_error("bad base64 character");
      }
    }
    const std::uint32_t w = (std::uint32_t(v[0]) << 18) | (std::uint32_t(v[1]) << 12) |
                            (std::uint32_t(v[2]) << 6) | std::uint32_t(v[3]);
    out.push_back(static_cast<unsigned char>(w >> 16));
    if (pad < 2) out.push_back(static_cast<unsigned char>((w >> 8) & 255));
    if (pad < 1) out.push_back(static_cast<unsigned char>(w & 255));
  }
  return out;
}

std::string attr(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const auto p = tag.find(key);
  if (p == std::string::npos) return {};
  const auto q = tag.find('"', p + key.size());
  return tag.substr(p + key.size(), q - p - key.size());
}

struct Array {
  std::string type;
  int components = 1;
  std::vector<unsigned char> bytes;
};

// All DataArrays by Name. The payload is base64(UInt32 header) = 8 chars, then
// base64(data); the header must equal the data's byte count.
std::map<std::string, Array> parse_arrays(const std::string& xml) {
  std::map<std::string, Array> out;
  std::size_t pos = 0;
  while ((pos = xml.find("<DataArray", pos)) != std::string::npos) {
    const auto end_tag = xml.find('>', pos);
    const std::string tag = xml.substr(pos, end_tag - pos + 1);
    const auto close = xml.find("</DataArray>", end_tag);
    std::string body;
    for (std::size_t i = end_tag + 1; i < close; ++i)
      if (!std::isspace(static_cast<unsigned char>(xml[i]))) body += xml[i];
    EXPECT_EQ(attr(tag, "format"), "binary") << tag;
    Array a;
    a.type = attr(tag, "type");
    const std::string nc = attr(tag, "NumberOfComponents");
    a.components = nc.empty() ? 1 : std::stoi(nc);
    const auto header = b64decode(body.substr(0, 8));
    EXPECT_EQ(header.size(), 4u);
    std::uint32_t nbytes = 0;
    for (int k = 3; k >= 0; --k) nbytes = (nbytes << 8) | header[static_cast<std::size_t>(k)];
    a.bytes = b64decode(body.substr(8));
    EXPECT_EQ(a.bytes.size(), nbytes) << tag;
    out[attr(tag, "Name")] = a;
    pos = close;
  }
  return out;
}

template <class T>
std::vector<T> as(const Array& a) {
  std::vector<T> v(a.bytes.size() / sizeof(T));
  std::memcpy(v.data(), a.bytes.data(), v.size() * sizeof(T));
  return v;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("slosh_test_vtk_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Vtk, Base64KnownVectors) {
  auto enc = [](const std::string& s) {
    return slosh::base64_encode(reinterpret_cast<const unsigned char*>(s.data()), s.size());
  };
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foob"), "Zm9vYg==");
  EXPECT_EQ(enc("fooba"), "Zm9vYmE=");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
  // All byte values round-trip through the independent decoder.
  std::vector<unsigned char> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<unsigned char>(i);
  EXPECT_EQ(b64decode(slosh::base64_encode(all.data(), all.size())), all);
}

TEST(Vtk, SnapshotRoundTrip) {
  const fs::path dir = temp_dir("snap");
  const std::size_t n = 7;  // not a multiple of 3: exercises base64 padding
  std::vector<double> x(n), y(n), rho(n), p(n), u(2 * n), id(n), fsf(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    x[i] = 0.1 * s + 1.0 / 3.0;
    y[i] = -0.05 * s * s + 1e-300;
    rho[i] = 1000.0 + s / 7.0;
    p[i] = -12.5 + s * std::sqrt(2.0);
    u[2 * i] = 0.01 * s;
    u[2 * i + 1] = -0.02 * s + 1e-17;
    id[i] = static_cast<double>(100 + 3 * i);
    fsf[i] = (i % 3 == 0) ? 1 : 0;
  }
  const std::vector<slosh::VtkField> fields{{"rho", 1, rho, false},
                                            {"p", 1, p, false},
                                            {"u", 2, u, false},
                                            {"id", 1, id, true},
                                            {"free_surface", 1, fsf, true}};
  const fs::path file = dir / "snap_0001.vtu";
  slosh::write_vtu(file.string(), x, y, fields, 1.25);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));

  const std::string xml = slurp(file);
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_NE(xml.find("type=\"UnstructuredGrid\""), std::string::npos);
  EXPECT_NE(xml.find("byte_order=\"LittleEndian\""), std::string::npos);
  EXPECT_NE(xml.find("header_type=\"UInt32\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfPoints=\"7\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfCells=\"7\""), std::string::npos);
  EXPECT_NE(xml.find("</VTKFile>"), std::string::npos);

  const auto arrays = parse_arrays(xml);
  for (const char* name : {"TimeValue", "rho", "p", "u", "id", "free_surface", "Points",
                           "connectivity", "offsets", "types"})
    EXPECT_TRUE(arrays.count(name)) << name;

  EXPECT_EQ(as<double>(arrays.at("TimeValue")), std::vector<double>{1.25});
  EXPECT_EQ(arrays.at("rho").type, "Float64");
  EXPECT_EQ(as<double>(arrays.at("rho")), rho);
  EXPECT_EQ(as<double>(arrays.at("p")), p);

  // Vectors: 3 components, z = 0.
  const Array& ua = arrays.at("u");
  EXPECT_EQ(ua.type, "Float64");
  EXPECT_EQ(ua.components, 3);
  const auto uv = as<double>(ua);
  ASSERT_EQ(uv.size(), 3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(uv[3 * i], u[2 * i]);
    EXPECT_EQ(uv[3 * i + 1], u[2 * i + 1]);
    EXPECT_EQ(uv[3 * i + 2], 0.0);
  }

  // Integer fields: Int64.
  EXPECT_EQ(arrays.at("id").type, "Int64");
  const auto idv = as<std::int64_t>(arrays.at("id"));
  const auto fsv = as<std::int64_t>(arrays.at("free_surface"));
  ASSERT_EQ(idv.size(), n);
  ASSERT_EQ(fsv.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(idv[i], static_cast<std::int64_t>(100 + 3 * i));
    EXPECT_EQ(fsv[i], i % 3 == 0 ? 1 : 0);
  }

  // Points (z = 0) and cells: one vertex per point.
  const Array& pa = arrays.at("Points");
  EXPECT_EQ(pa.components, 3);
  const auto pts = as<double>(pa);
  ASSERT_EQ(pts.size(), 3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(pts[3 * i], x[i]);
    EXPECT_EQ(pts[3 * i + 1], y[i]);
    EXPECT_EQ(pts[3 * i + 2], 0.0);
  }
  const auto conn = as<std::int64_t>(arrays.at("connectivity"));
  const auto offs = as<std::int64_t>(arrays.at("offsets"));
  ASSERT_EQ(arrays.at("types").type, "UInt8");
  const auto types = arrays.at("types").bytes;
  ASSERT_EQ(conn.size(), n);
  ASSERT_EQ(offs.size(), n);
  ASSERT_EQ(types.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(conn[i], static_cast<std::int64_t>(i));
    EXPECT_EQ(offs[i], static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(types[i], 1);  // VTK_VERTEX
  }
  fs::remove_all(dir);
}

TEST(Vtk, EmptySnapshotAndBadArguments) {
  const fs::path dir = temp_dir("bad");
  const fs::path file = dir / "empty.vtu";
  slosh::write_vtu(file.string(), {}, {}, {{"rho", 1, {}, false}}, 0.0);
  const auto arrays = parse_arrays(slurp(file));
  EXPECT_TRUE(arrays.at("rho").bytes.empty());
  EXPECT_TRUE(arrays.at("Points").bytes.empty());

  const std::vector<double> x{0, 1}, y{0, 1};
  EXPECT_THROW(slosh::write_vtu(file.string(), x, {0.0}, {}, 0), std::invalid_argument);
  EXPECT_THROW(slosh::write_vtu(file.string(), x, y, {{"rho", 1, {1.0}, false}}, 0),
               std::invalid_argument);
  EXPECT_THROW(slosh::write_vtu(file.string(), x, y, {{"u", 0, {}, false}}, 0),
               std::invalid_argument);
  EXPECT_THROW(slosh::write_vtu(file.string(), x, y, {{"", 1, {1.0, 2.0}, false}}, 0),
               std::invalid_argument);
  EXPECT_THROW(slosh::write_vtu(file.string(), x, y,
                                {{"a", 1, {1.0, 2.0}, false}, {"a", 1, {1.0, 2.0}, false}}, 0),
               std::invalid_argument);
  EXPECT_THROW(slosh::write_vtu((dir / "no_such_dir" / "a.vtu").string(), x, y, {}, 0),
               slosh::InputError);
  fs::remove_all(dir);
}

TEST(Vtk, PvdListsTheFiles) {
  const fs::path dir = temp_dir("pvd");
  fs::create_directories(dir / "vtk");
  slosh::PvdWriter pvd((dir / "particles.pvd").string());
  const std::vector<double> times{0.0, 0.5, 1.0 / 3.0};
  std::vector<std::string> names;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string rel = "vtk/particles_" + std::to_string(k) + ".vtu";
    slosh::write_vtu((dir / rel).string(), {0.0}, {0.0}, {}, times[k]);
    pvd.add(times[k], rel);
    names.push_back(rel);
    pvd.write();  // rewritable after every snapshot
  }
  const std::string xml = slurp(dir / "particles.pvd");
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  EXPECT_NE(xml.find("type=\"Collection\""), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "particles.pvd.tmp"));
  std::size_t pos = 0, k = 0;
  while ((pos = xml.find("<DataSet", pos)) != std::string::npos) {
    const std::string tag = xml.substr(pos, xml.find('>', pos) - pos + 1);
    ASSERT_LT(k, names.size());
    EXPECT_EQ(attr(tag, "file"), names[k]);
    EXPECT_EQ(std::stod(attr(tag, "timestep")), times[k]);  // %.17g round-trips
    EXPECT_TRUE(fs::exists(dir / attr(tag, "file")));
    ++k;
    ++pos;
  }
  EXPECT_EQ(k, names.size());
  fs::remove_all(dir);
}

// ------------------------------------------------------------------ snapshot fields


namespace slosh {
namespace {

// After a step the Rhs fields belong to the step's last RK stage, evaluated at the predicted
// state y0 + dt k3. refresh_fields() must make them those of the state the snapshot shows
// (the pressure then is the equation of state of the particles' own density, exactly), and
// must leave the reported force and the trajectory alone.
TEST(VtkFields, RefreshGivesTheFieldsOfTheCurrentState) {
  Case c = builtin_case("water-forced");
  c.numerics.N = 8;
  Simulation a(c, 1), b(c, 1);
  for (int k = 0; k < 5; ++k) {
    a.step();
    b.step();
  }
  const Physics& ph = a.physics();
  auto max_eos_error = [&](const Simulation& s) {
    double e = 0;
    const auto p = s.rhs().pressure();
    for (std::size_t i = 0; i < s.particles().size(); ++i)
      e = std::max(e, std::fabs(p[i] - ph.c0 * ph.c0 * (s.particles().rho[i] - ph.rho0)));
    return e;
  };
  const double stale = max_eos_error(a);
  EXPECT_GT(stale, 0.0) << "fields after a step already match the final state";
  const double Fy = a.last_force();
  a.refresh_fields();
  EXPECT_EQ(max_eos_error(a), 0.0);
  EXPECT_EQ(a.last_force(), Fy);
  for (int k = 0; k < 5; ++k) {
    a.step();
    b.step();
  }
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    ASSERT_EQ(a.particles().x[i], b.particles().x[i]) << i;
    ASSERT_EQ(a.particles().rho[i], b.particles().rho[i]) << i;
  }
  EXPECT_EQ(a.residual(), b.residual());
}

}  // namespace
}  // namespace slosh
