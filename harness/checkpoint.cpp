#include "checkpoint.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "atomic_file.hpp"
#include "bytes.hpp"
#include "case_io.hpp"
#include "errors.hpp"
#include "run_report.hpp"

namespace slosh {
namespace {

constexpr char kMagic[8] = {'S', 'L', 'O', 'S', 'H', 'C', 'K', '\n'};
constexpr std::uint32_t kFormat = 6;  // 2: the cursor holds the VTK interval; 3: kappa, IMEX counts; 4: time_step.limited_by; 5: the series' steps and acoustic_steps; 6: the relaxed shifting velocity
constexpr std::uint32_t kByteOrder = 0x01020304u;

}  // namespace

std::string continuation_key(const Case& c, std::uint64_t seed) {
  Case k = c;
  k.time.periods = 0;
  return case_hash(k, seed);
}

void write_checkpoint(const std::string& path, const Case& c, std::uint64_t seed,
                      const Simulation& sim, const RunCursor& cursor,
                      const std::vector<RunSegment>& segments) {
  // streamed into the file, so that no copy of the state is held in memory
  write_file_atomic(path, [&](std::ostream& out) {
    ByteWriter w(out);
    for (char ch : kMagic) w.put(ch);
    w.put(kFormat);
    w.put(kByteOrder);
    for (std::uint8_t size : {std::uint8_t(sizeof(long)), std::uint8_t(sizeof(double))})
      w.put(size);
    w.put_string(SLOSH_VERSION);
    w.put_string(continuation_key(c, seed));
    w.put(seed);
    w.put_string(case_to_json(c).dump());  // for a reader of the file; not used to resume
    w.put(sim.time());
    w.put(sim.steps());
    w.put<std::uint64_t>(segments.size());
    for (const RunSegment& s : segments) {
      w.put(s.threads);
      w.put(s.steps_from);
      w.put(s.steps_to);
      w.put(s.t_from);
      w.put(s.t_to);
      w.put(s.wall_seconds);
      w.put_string(s.version);
    }
    sim.save_state(w);
    save_cursor(cursor, w);
    w.flush();
    const std::uint64_t sum = w.checksum();  // FNV-1a of every byte before it
    out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
  });
}

CheckpointMatch read_checkpoint(const std::string& path, const Case& c, std::uint64_t seed,
                                Simulation& sim, RunCursor& cursor,
                                std::vector<RunSegment>& segments, std::string* why) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return CheckpointMatch::Absent;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": not a regular file (the run's checkpoint goes there); remove it");
  }
  // read in one piece of the file's size (no second copy: the state is held once more by
  // load_state until it replaces the particles)
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : -1;
  if (size < 0) throw InputError(path + ": cannot read the checkpoint");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) throw InputError(path + ": cannot read the checkpoint");
  auto bad = [&](const std::string& what) {
    return InputError(path + ": not a usable slosh checkpoint (" + what +
                      "); delete it to start the run afresh");
  };
  if (bytes.size() < sizeof kMagic + sizeof(std::uint64_t) ||
      std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw bad("no checkpoint header");
  std::uint64_t sum = 0;
  std::memcpy(&sum, bytes.data() + bytes.size() - sizeof sum, sizeof sum);
  const std::size_t body_size = bytes.size() - sizeof sum;
  try {
    ByteReader r(bytes, body_size);
    for (std::size_t k = 0; k < sizeof kMagic; ++k) r.get<char>();
    if (r.get<std::uint32_t>() != kFormat) throw bad("another checkpoint format");
    if (r.get<std::uint32_t>() != kByteOrder || r.get<std::uint8_t>() != sizeof(long) ||
        r.get<std::uint8_t>() != sizeof(double))
      throw bad("written on a machine with another byte order or type sizes");
    if (fnv1a(bytes.data(), body_size) != sum) throw bad("checksum mismatch: damaged");
    const std::string version = r.get_string();
    const std::string key = r.get_string();
    const auto file_seed = r.get<std::uint64_t>();
    r.get_string();  // the case as JSON
    const double t = r.get<double>();
    const long steps = r.get<long>();
    if (version != SLOSH_VERSION || key != continuation_key(c, seed) || file_seed != seed) {
      if (why) {
        std::ostringstream os;
        os << "it belongs to another run (program " << version << ", seed " << file_seed
           << ", case key " << key << "; this run: " << SLOSH_VERSION << ", " << seed << ", "
           << continuation_key(c, seed) << ")";
        *why = os.str();
      }
      return CheckpointMatch::OtherRun;
    }
    const double t_end = c.time.periods / c.motion.f;
    if (t > t_end * (1.0 + 1e-12)) {
      if (why) {
        std::ostringstream os;
        os.precision(6);
        os << "it is at t/T = " << t * c.motion.f << " (step " << steps
           << "), past this run's end at t/T = " << c.time.periods;
        *why = os.str();
      }
      return CheckpointMatch::PastEnd;
    }
    const auto nseg = r.get<std::uint64_t>();
    if (nseg > 100000) throw bad("implausible segment count");
    std::vector<RunSegment> segs(static_cast<std::size_t>(nseg));
    for (RunSegment& s : segs) {
      s.threads = r.get<int>();
      s.steps_from = r.get<long>();
      s.steps_to = r.get<long>();
      s.t_from = r.get<double>();
      s.t_to = r.get<double>();
      s.wall_seconds = r.get<double>();
      s.version = r.get_string();
    }
    sim.load_state(r);
    RunCursor cur;
    load_cursor(cur, r);
    if (!r.at_end()) throw bad("trailing bytes");
    cursor = std::move(cur);
    segments = std::move(segs);
    return CheckpointMatch::Resumed;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw bad(e.what());
  }
}

}  // namespace slosh
