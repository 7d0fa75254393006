// Checkpoint and restart: a run stopped after any step and continued from its saved state
// (Simulation::save_state + RunCursor) ends bit for bit where the uninterrupted run ends, for a
// forced and a coupled tank; the checkpoint file refuses another run's state, a damaged file
// and a state past the end.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bytes.hpp"
#include "case_io.hpp"
#include "checkpoint.hpp"
#include "errors.hpp"
#include "simulation.hpp"

namespace slosh {
namespace {

namespace fs = std::filesystem;

Case small_case(const std::string& name, int N, double periods) {
  Case c = builtin_case(name);
  c.numerics.N = N;
  c.time.periods = periods;
  return c;
}

/// The state a run ends in, compared bit for bit.
struct Final {
  RunResult r;
  std::vector<double> x, y, u, v, rho;
  std::vector<std::int64_t> id;
  EnergyIntegrals I;
  TankKinematics tank;
  long reflections = 0;
  std::array<long, Simulation::kStepLimits> limited_by{};
};

Final final_of(const Simulation& s, RunResult r) {
  Final f;
  f.r = std::move(r);
  const Particles& p = s.particles();
  f.x = p.x;
  f.y = p.y;
  f.u = p.u;
  f.v = p.v;
  f.rho = p.rho;
  f.id = p.id;
  f.I = s.integrals();
  f.tank = s.tank();
  f.reflections = s.reflections();
  f.limited_by = s.limited_by();
  return f;
}

void expect_identical(const Final& a, const Final& b) {
  ASSERT_EQ(a.r.status, RunStatus::Ok) << a.r.message;
  ASSERT_EQ(b.r.status, RunStatus::Ok) << b.r.message;
  EXPECT_EQ(a.r.steps, b.r.steps);
  EXPECT_EQ(a.r.checked_steps, b.r.checked_steps);
  EXPECT_EQ(a.r.t_reached, b.r.t_reached);
  EXPECT_EQ(a.r.max_abs_residual_over_dE, b.r.max_abs_residual_over_dE);
  EXPECT_EQ(a.r.series.names, b.r.series.names);
  EXPECT_EQ(a.r.series.columns, b.r.series.columns);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.rho, b.rho);
  EXPECT_EQ(a.id, b.id);
  for (int q = 0; q < EnergyIntegrals::kCount; ++q) EXPECT_EQ(a.I.data()[q], b.I.data()[q]) << q;
  EXPECT_EQ(a.I.E_wall, b.I.E_wall);
  EXPECT_EQ(a.tank.y, b.tank.y);
  EXPECT_EQ(a.tank.v, b.tank.v);
  EXPECT_EQ(a.tank.a, b.tank.a);
  EXPECT_EQ(a.reflections, b.reflections);
  EXPECT_EQ(a.limited_by, b.limited_by);
}

/// Runs c uninterrupted, then again stopped after stop_step steps, saved, restored into a
/// fresh Simulation and continued; both must end in the same bits.
void check_stop_and_continue(const Case& c, long stop_step, double vtk_interval = 0) {
  Simulation whole(c, 7);
  std::vector<double> vtk_whole;
  RunControl cw;
  if (vtk_interval > 0) {
    cw.vtk_interval = vtk_interval;
    cw.vtk = [&](const Simulation& s) { vtk_whole.push_back(s.time()); };
  }
  const Final a = final_of(whole, whole.run(cw));
  ASSERT_GT(a.r.steps, stop_step + 10) << "the stop must fall inside the run";

  ByteWriter saved;
  long checkpoints = 0;
  Simulation first(c, 7);
  RunControl c1 = cw;
  std::vector<double> vtk_parts;
  if (vtk_interval > 0) c1.vtk = [&](const Simulation& s) { vtk_parts.push_back(s.time()); };
  c1.stop_requested = [&] { return first.steps() >= stop_step; };
  c1.checkpoint = [&](const Simulation& s, const RunCursor& cur) {
    ++checkpoints;
    s.save_state(saved);
    save_cursor(cur, saved);
  };
  const RunResult r1 = first.run(c1);
  ASSERT_EQ(r1.status, RunStatus::Interrupted) << r1.message;
  EXPECT_EQ(r1.steps, stop_step);
  EXPECT_EQ(checkpoints, 1);

  Simulation second(c, 7);
  ByteReader in(saved.bytes());
  second.load_state(in);
  RunCursor cursor;
  load_cursor(cursor, in);
  EXPECT_TRUE(in.at_end());
  EXPECT_EQ(second.steps(), stop_step);
  RunControl c2 = c1;
  c2.stop_requested = {};
  c2.checkpoint = {};
  c2.resume = &cursor;
  const Final b = final_of(second, second.run(c2));
  expect_identical(a, b);
  if (vtk_interval > 0) {
    EXPECT_EQ(vtk_parts, vtk_whole);  // no snapshot lost or repeated
    EXPECT_GE(vtk_whole.size(), 3u);
  }
}

TEST(Checkpoint, ForcedRunContinuesBitForBit) {
  // water-forced N = 10 over 0.3 T, stopped at step 77 (between two output rows, after the
  // first reorder), with VTK snapshots every 0.05 T
  const Case c = small_case("water-forced", 10, 0.3);
  check_stop_and_continue(c, 77, 0.05 / c.motion.f);
}

TEST(Checkpoint, CoupledRunContinuesBitForBit) {
  // the tank state (y, v, a) and the friction and lab-frame integrals carry over too
  check_stop_and_continue(small_case("water-coupled", 10, 0.3), 101);
}

TEST(Checkpoint, ImexRunContinuesBitForBit) {
  // ARK4 with its step-size control: the allowed next step and the solver counts carry over
  Case c = small_case("water-coupled", 10, 0.3);
  c.numerics.integrator = Integrator::ARK4;
  check_stop_and_continue(c, 23);
}

TEST(Checkpoint, ImexRunWithRelaxedShiftingContinuesBitForBit) {
  // numerics.shift_relax: the relaxed shifting velocity is part of the state
  Case c = small_case("water-forced", 10, 0.3);
  c.numerics.integrator = Integrator::ARK4;
  c.numerics.shift_relax = 3;
  check_stop_and_continue(c, 23);
}

TEST(Bytes, StreamingWriterWritesTheSameBytesAndChecksum) {
  // small values around the block boundary, an array longer than a block, a string
  std::vector<double> big(ByteWriter::kBlock / sizeof(double) + 3);
  for (std::size_t k = 0; k < big.size(); ++k) big[k] = 0.1 * static_cast<double>(k) - 7.0;
  const std::string text = "water-forced";
  auto fill = [&](ByteWriter& w) {
    for (int k = 0; k < 3; ++k) {
      for (std::size_t i = 0; i < ByteWriter::kBlock / 8 - 2; ++i) w.put<std::uint64_t>(i);
      w.put_vector(big);
      w.put_string(text);
      w.put(std::int8_t(k));
    }
  };
  ByteWriter mem;
  fill(mem);
  std::ostringstream os;
  ByteWriter stream(os);
  fill(stream);
  EXPECT_THROW(stream.bytes(), std::logic_error);
  stream.flush();
  ASSERT_EQ(os.str().size(), mem.bytes().size());
  EXPECT_TRUE(os.str() == mem.bytes());
  EXPECT_EQ(stream.checksum(), mem.checksum());
  EXPECT_EQ(mem.checksum(), fnv1a_continue(kFnv1aBasis, mem.bytes().data(), mem.bytes().size()));
  // the hash continues: two halves give the hash of the whole
  const std::string& b = mem.bytes();
  EXPECT_EQ(fnv1a_continue(fnv1a_continue(kFnv1aBasis, b.data(), 1000), b.data() + 1000,
                           b.size() - 1000),
            mem.checksum());
  // a reader limited to the first n bytes stops there
  ByteReader r(b, 8);
  EXPECT_EQ(r.get<std::uint64_t>(), 0u);
  EXPECT_TRUE(r.at_end());
  EXPECT_THROW(r.get<char>(), std::runtime_error);
}

TEST(Checkpoint, StateDoesNotFitAnotherCase) {
  Simulation a(small_case("water-forced", 10, 0.1), 7);
  ByteWriter w;
  a.save_state(w);
  Simulation b(small_case("water-forced", 12, 0.1), 7);
  ByteReader r(w.bytes());
  EXPECT_THROW(b.load_state(r), std::runtime_error);  // particle count
  const std::string half = w.bytes().substr(0, w.bytes().size() / 2);
  ByteReader cut(half);
  Simulation c(small_case("water-forced", 10, 0.1), 7);
  EXPECT_THROW(c.load_state(cut), std::runtime_error);  // truncated
}

class CheckpointFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("slosh_test_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "checkpoint.bin").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Writes the checkpoint of c (seed 7) stopped after `steps` steps.
  void write_stopped(const Case& c, long steps) {
    Simulation s(c, 7);
    RunControl k;
    k.stop_requested = [&] { return s.steps() >= steps; };
    k.checkpoint = [&](const Simulation& sim, const RunCursor& cur) {
      write_checkpoint(path_, c, 7, sim, cur,
                       {RunSegment{1, 0, sim.steps(), 0, sim.time(), 0.5, SLOSH_VERSION}});
    };
    ASSERT_EQ(s.run(k).status, RunStatus::Interrupted);
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(CheckpointFile, RoundTripAndMatching) {
  const Case c = small_case("water-forced", 8, 0.2);
  write_stopped(c, 20);
  RunCursor cur;
  std::vector<RunSegment> segs;
  std::string why;
  {
    Simulation s(c, 7);
    ASSERT_EQ(read_checkpoint(path_, c, 7, s, cur, segs, &why), CheckpointMatch::Resumed);
    EXPECT_EQ(s.steps(), 20);
    ASSERT_EQ(segs.size(), 1u);
    EXPECT_EQ(segs[0].steps_to, 20);
    EXPECT_EQ(segs[0].wall_seconds, 0.5);
    EXPECT_EQ(cur.checked_steps, 20);
  }
  {
    // a longer run of the same case continues it (only the end time differs)
    Case longer = c;
    longer.time.periods = 2;
    Simulation s(longer, 7);
    EXPECT_EQ(read_checkpoint(path_, longer, 7, s, cur, segs, &why), CheckpointMatch::Resumed);
  }
  {
    Simulation s(c, 8);  // another seed
    EXPECT_EQ(read_checkpoint(path_, c, 8, s, cur, segs, &why), CheckpointMatch::OtherRun);
    EXPECT_NE(why.find("another run"), std::string::npos) << why;
    EXPECT_EQ(s.steps(), 0);
  }
  {
    Case other = c;
    other.numerics.cfl *= 0.9;  // anything but the end time makes it another run
    Simulation s(other, 7);
    EXPECT_EQ(read_checkpoint(path_, other, 7, s, cur, segs, &why), CheckpointMatch::OtherRun);
  }
  {
    Case shorter = c;
    shorter.time.periods = 1e-4;  // ends before the checkpoint's time
    Simulation s(shorter, 7);
    EXPECT_EQ(read_checkpoint(path_, shorter, 7, s, cur, segs, &why), CheckpointMatch::PastEnd);
    EXPECT_NE(why.find("past this run's end"), std::string::npos) << why;
  }
  {
    Simulation s(c, 7);
    EXPECT_EQ(read_checkpoint((dir_ / "none.bin").string(), c, 7, s, cur, segs, &why),
              CheckpointMatch::Absent);
  }
}

TEST_F(CheckpointFile, DamagedOrForeignFileIsAnInputError) {
  const Case c = small_case("water-forced", 8, 0.2);
  write_stopped(c, 20);
  std::string bytes;
  {
    std::ifstream f(path_, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    bytes = ss.str();
  }
  auto expect_input_error = [&](const std::string& content, const std::string& needle) {
    {
      std::ofstream f(path_, std::ios::binary | std::ios::trunc);
      f << content;
    }
    Simulation s(c, 7);
    RunCursor cur;
    std::vector<RunSegment> segs;
    try {
      read_checkpoint(path_, c, 7, s, cur, segs, nullptr);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path_), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;  // one bit in the particle data
  expect_input_error(flipped, "checksum");
  expect_input_error(bytes.substr(0, bytes.size() - 100), "checksum");
  expect_input_error("{\"schema\": \"slosh-study.run/1\"}\n", "no checkpoint header");
  expect_input_error("", "no checkpoint header");
}

}  // namespace
}  // namespace slosh
