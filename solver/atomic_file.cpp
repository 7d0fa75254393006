#include "atomic_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "errors.hpp"

namespace slosh {
namespace {

std::string temp_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  return path + ".tmp." + host_tag() + "." + std::to_string(::getpid()) + "." +
         std::to_string(counter++);
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 9 &&
         std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

/// The files slosh writes through write_file_atomic (in a run, ensemble or study folder and
/// its vtk/): only their temp files are ever removed, never a user's file of a similar name.
bool slosh_output_name(const std::string& base) {
  static const char* const names[] = {"run.json",      "series.csv",       "tank_motion.csv",
                                      "checkpoint.bin", "ensemble.json",   "convergence.json",
                                      "run.pvd"};
  for (const char* n : names) {
    if (base == n) return true;
  }
  // snapshot_NNNNN.vtu
  return base.size() > 13 && base.rfind("snapshot_", 0) == 0 &&
         base.compare(base.size() - 4, 4, ".vtu") == 0 &&
         all_digits(base.substr(9, base.size() - 13));
}

/// The process id in the name of a temp file of a slosh output (OUTPUT.tmp.HOST.PID.N, or
/// OUTPUT.tmp.PID.N as older builds named them) or of a folder probe (.slosh-probe.HOST.PID)
/// written by this machine; 0 for any other name.
long own_machine_pid(const std::string& name) {
  std::string rest;  // HOST.PID, or PID
  if (name.rfind(".slosh-probe.", 0) == 0) {
    rest = name.substr(13);
    if (rest.find('.') == std::string::npos) return 0;  // the probe always names its host
  } else {
    const std::size_t tmp = name.find(".tmp.");
    const std::size_t last = name.rfind('.');
    if (tmp == std::string::npos || last <= tmp + 4 || !all_digits(name.substr(last + 1)) ||
        !slosh_output_name(name.substr(0, tmp)))
      return 0;
    rest = name.substr(tmp + 5, last - tmp - 5);
  }
  const std::size_t dot = rest.rfind('.');
  const std::string pid = dot == std::string::npos ? rest : rest.substr(dot + 1);
  if (dot != std::string::npos && rest.substr(0, dot) != host_tag()) return 0;
  return all_digits(pid) ? std::stol(pid) : 0;
}

}  // namespace

const std::string& host_tag() {
  static const std::string tag = [] {
    char buf[256] = {};
    if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return std::string("localhost");
    std::string h(buf);
    for (char& ch : h) {  // a file name part: no separators
      if (ch == '/' || ch == '\\' || static_cast<unsigned char>(ch) < 0x20) ch = '_';
    }
    return h;
  }();
  return tag;
}

void remove_stale_temporaries(const std::string& dir) {
  namespace fs = std::filesystem;
  // A temp file lives for the seconds its write takes; one older than this whose process is
  // gone was left by a kill. The age also spares a live writer that this machine cannot see
  // (another PID namespace under the same host name, a container).
  constexpr auto kMinAge = std::chrono::minutes(5);
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = own_machine_pid(name);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours
    std::error_code age_ec;
    const auto written = fs::last_write_time(it->path(), age_ec);
    if (age_ec || fs::file_time_type::clock::now() - written < kMinAge) continue;
    std::error_code rm;
    fs::remove(it->path(), rm);
  }
}

void write_text_atomic(const std::string& path, const std::string& content) {
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  });
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = temp_name(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write (cannot create " + tmp + ")");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::remove(tmp.c_str());
      throw;
    }
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": cannot write (write to " + tmp + " failed)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write (rename from " + tmp + " failed)");
  }
}

}  // namespace slosh
