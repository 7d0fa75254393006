// Atomic text-file writes, shared by the solver's own output (tank_motion.csv) and the
// harness's reports.
#pragma once
#include <functional>
#include <ostream>
#include <string>

namespace slosh {

/// Writes `content` to `path` atomically: a temp file in the same directory,
/// PATH.tmp.HOST.PID.N (unique per machine, process and call, since MPI ranks share
/// directories), then rename. Readers see the old
/// file or the new one, never a partial one (no fsync). Throws InputError naming the path
/// when it cannot be written.
void write_text_atomic(const std::string& path, const std::string& content);

/// The same, with the content written into the temp file's stream by `write` (for large
/// binary files that should not be built in memory first). If `write` throws, the temp file
/// is removed and the exception passes on; `path` is left as it was.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

/// This machine's name as the temp files carry it (gethostname; "localhost" if unknown).
const std::string& host_tag();

/// Removes, from directory `dir` (not below it), the temp files of slosh's outputs (run.json,
/// series.csv, tank_motion.csv, checkpoint.bin, ensemble.json, convergence.json, run.pvd,
/// snapshot_NNNNN.vtu) and the probe files of ensure_directory (.slosh-probe.HOST.PID) that a
/// killed process of this machine left: HOST this machine's (older builds' OUTPUT.tmp.PID.N
/// count as this machine's), PID no longer alive, and written over 5 minutes ago. Every other
/// file stays. Errors are ignored (a cleanup, not a check).
void remove_stale_temporaries(const std::string& dir);

}  // namespace slosh
