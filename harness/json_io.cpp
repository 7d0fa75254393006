#include "json_io.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "atomic_file.hpp"
#include "errors.hpp"

namespace slosh {
namespace fs = std::filesystem;

void write_json_atomic(const std::string& path, const nlohmann::json& j, int indent) {
  // error_handler::replace: a member's message with invalid UTF-8 must not lose the report.
  write_text_atomic(path,
                    j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

nlohmann::json read_json_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(path + ": cannot read");
  try {
    return nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    if (auto close = what.find("] "); !what.empty() && what[0] == '[' && close != what.npos) {
      what = what.substr(close + 2);
    }
    throw InputError(path + ": malformed JSON: " + what);
  }
}

void ensure_directory(const std::string& path) {
  const std::string prefix = "--out " + path + ": cannot create/write the directory";
  if (path.empty()) throw InputError("--out: empty directory name");
  std::error_code ec;
  fs::create_directories(path, ec);
  std::error_code ec2;  // another MPI rank may have created it meanwhile
  if (ec && !fs::is_directory(path, ec2)) throw InputError(prefix + " (" + ec.message() + ")");
  if (!fs::is_directory(path, ec2)) throw InputError(prefix + " (not a directory)");
  const std::string probe =
      (fs::path(path) / (".slosh-probe." + host_tag() + "." + std::to_string(::getpid())))
          .string();
  {
    std::ofstream out(probe, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(prefix + " (cannot create a file in it)");
  }
  std::remove(probe.c_str());
  // what a killed run of this machine left half-written (its reports are whole: renamed)
  remove_stale_temporaries(path);
}

void check_report_files(const std::string& dir, std::initializer_list<const char*> files) {
  for (const char* name : files) {
    const fs::path p = fs::path(dir) / name;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || !fs::exists(st)) continue;
    const fs::file_status target = fs::status(p, ec);
    if (ec) continue;  // a dangling link: the rename replaces it
    if (!fs::is_regular_file(target)) {
      throw InputError(p.string() + ": not a regular file (" +
                       (fs::is_directory(target) ? std::string("a directory") : "another kind") +
                       "): the report could not be written there; remove or rename it");
    }
  }
}

}  // namespace slosh
