// VTK XML writers (.vtu snapshots, .pvd collection) with our own base64 encoder.
#include "vtk.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "atomic_file.hpp"
#include "errors.hpp"

namespace slosh {
namespace {

static_assert(std::endian::native == std::endian::little,
              "vtk.cpp writes native bytes and declares byte_order=\"LittleEndian\"");

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string format_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Inline binary payload: base64(UInt32 byte count) + base64(bytes).
template <class T>
std::string binary_payload(const std::vector<T>& values) {
  const std::size_t nbytes = values.size() * sizeof(T);
  if (nbytes > 0xFFFFFFFFull)
    throw std::invalid_argument("write_vtu: a data array exceeds 4 GiB (UInt32 header)");
  const auto header = static_cast<std::uint32_t>(nbytes);
  unsigned char hb[sizeof header];
  std::memcpy(hb, &header, sizeof header);
  return base64_encode(hb, sizeof hb) +
         base64_encode(reinterpret_cast<const unsigned char*>(values.data()), nbytes);
}

template <class T>
void data_array(std::ostream& os, const char* type, const std::string& name, int components,
                const std::vector<T>& values, const char* indent) {
  os << indent << "<DataArray type=\"" << type << "\" Name=\"" << xml_escape(name) << "\"";
  if (components != 1) os << " NumberOfComponents=\"" << components << "\"";
  os << " format=\"binary\">\n"
     << indent << "  " << binary_payload(values) << "\n"
     << indent << "</DataArray>\n";
}

}  // namespace

std::string base64_encode(const unsigned char* bytes, std::size_t n) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) |
                            std::uint32_t{bytes[i + 2]};
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = n - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    if (rest == 2) v |= std::uint32_t{bytes[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

void write_vtu(const std::string& path, const std::vector<double>& x, const std::vector<double>& y,
               const std::vector<VtkField>& point_fields, double time) {
  if (x.size() != y.size())
    throw std::invalid_argument("write_vtu: x and y differ in size (" + std::to_string(x.size()) +
                                " vs " + std::to_string(y.size()) + ")");
  const std::size_t n = x.size();
  std::set<std::string> names;
  for (const VtkField& f : point_fields) {
    if (f.name.empty()) throw std::invalid_argument("write_vtu: a field has an empty name");
    if (!names.insert(f.name).second)
      throw std::invalid_argument("write_vtu: duplicate field name '" + f.name + "'");
    if (f.components < 1)
      throw std::invalid_argument("write_vtu: field '" + f.name + "' has components < 1");
    if (f.data.size() != n * static_cast<std::size_t>(f.components))
      throw std::invalid_argument("write_vtu: field '" + f.name + "' has " +
                                  std::to_string(f.data.size()) + " values, expected " +
                                  std::to_string(n * static_cast<std::size_t>(f.components)));
  }

  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\""
     << " header_type=\"UInt32\">\n"
     << "  <UnstructuredGrid>\n"
     << "    <FieldData>\n"
     << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\""
     << " format=\"binary\">\n"
     << "        " << binary_payload(std::vector<double>{time}) << "\n"
     << "      </DataArray>\n"
     << "    </FieldData>\n"
     << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n";

  const char* ind = "        ";
  os << "      <PointData>\n";
  for (const VtkField& f : point_fields) {
    const auto nc = static_cast<std::size_t>(f.components);
    if (f.integer) {
      std::vector<std::int64_t> v(f.data.size());
      for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = static_cast<std::int64_t>(std::llround(f.data[i]));
      data_array(os, "Int64", f.name, f.components, v, ind);
    } else if (nc == 2) {
      std::vector<double> v(3 * n, 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        v[3 * i] = f.data[2 * i];
        v[3 * i + 1] = f.data[2 * i + 1];
      }
      data_array(os, "Float64", f.name, 3, v, ind);
    } else {
      data_array(os, "Float64", f.name, f.components, f.data, ind);
    }
  }
  os << "      </PointData>\n";

  os << "      <Points>\n";
  {
    std::vector<double> p(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      p[3 * i] = x[i];
      p[3 * i + 1] = y[i];
    }
    data_array(os, "Float64", "Points", 3, p, ind);
  }
  os << "      </Points>\n";

  os << "      <Cells>\n";
  {
    std::vector<std::int64_t> conn(n), offs(n);
    for (std::size_t i = 0; i < n; ++i) {
      conn[i] = static_cast<std::int64_t>(i);
      offs[i] = static_cast<std::int64_t>(i + 1);
    }
    const std::vector<std::uint8_t> types(n, 1);  // VTK_VERTEX
    data_array(os, "Int64", "connectivity", 1, conn, ind);
    data_array(os, "Int64", "offsets", 1, offs, ind);
    data_array(os, "UInt8", "types", 1, types, ind);
  }
  os << "      </Cells>\n"
     << "    </Piece>\n"
     << "  </UnstructuredGrid>\n"
     << "</VTKFile>\n";
  write_text_atomic(path, os.str());
}

PvdWriter::PvdWriter(std::string pvd_path) : path_(std::move(pvd_path)) {}

void PvdWriter::add(double time, const std::string& vtu_relative_path) {
  entries_.push_back({time, vtu_relative_path});
}

void PvdWriter::write() const {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
     << "  <Collection>\n";
  for (const Entry& e : entries_)
    os << "    <DataSet timestep=\"" << format_double(e.time) << "\" group=\"\" part=\"0\" file=\""
       << xml_escape(e.file) << "\"/>\n";
  os << "  </Collection>\n"
     << "</VTKFile>\n";
  write_text_atomic(path_, os.str());
}

}  // namespace slosh
