// Crash consistency of the run output (issue 10; core/model/run_output.hpp): a run killed at a
// random moment — SIGKILL, or SIGTERM handled like Ctrl-C — with a frame every step and deflate
// on, on a sheet whose bonds keep failing across the kill, leaves a file that opens, and a
// restart from its last complete frame reproduces the uninterrupted run's file bit for bit,
// dataset by dataset. One stepper of every family. The storage-full path (a file-size limit,
// which the kernel enforces like a full disk) stops with exit code 3 before a frame that may not
// fit, and the restart from the file it leaves is bitwise too.
//
// What it catches: a non-SWMR writer (files torn by SIGKILL: "inflate() failed", truncated
// chunk indices), a commit record written before the frame's data, a restart that uses an
// incomplete frame, missing stepper or contact state in the restart data, a SIGTERM that kills
// instead of stopping, and a crash in libhdf5 after a failed write.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/run_output.hpp"
#include "tests/support/cli.hpp"

namespace fs = std::filesystem;
using qusi::model::h5::File;
using qusi::model::h5::Group;

namespace {

// A 6 × 8 bonded sheet of 200 m hexagons driven by a 1 m/s current into a coast column: with
// these strengths bonds fail from t ≈ 3.5 s to the end, in tension, compression and shear.
std::string kill_case_text() {
  std::string coast;
  for (int r = 0; r < 6; ++r) coast += (r ? ", " : "") + std::to_string(r * 8 + 7);
  return "[case]\nname = \"kill-test\"\n\n[time]\ndt_s = 0.05\nt_end_s = 7.0\n\n"
         "[output]\ninterval_s = 0.05\ndeflate_level = 1\n\n"
         "[elements]\nsource = \"lattice\"\n\n[elements.lattice]\nrows = 6\ncols = 8\n"
         "side_m = 200.0\ncentre_lon_deg = -170.0\ncentre_lat_deg = 72.0\nperturbation = 0.1\n"
         "seed = 3\n\n[[elements.set]]\nelements = [" +
         coast +
         "]\nkind = \"coast\"\n\n[bond]\ncompressive_strength_Pa = 1.0e4\n"
         "tensile_strength_Pa = -5.0e3\n\n[forcing.ocean]\nkind = \"uniform\"\neast = 1.0\n"
         "north = 0.0\n";
}

// Every dataset below a group, by path.
void list_datasets(const Group& g, const std::string& prefix, std::vector<std::string>& out) {
  for (const std::string& name : g.child_names()) {
    const std::string path = prefix + name;
    try {
      const Group child = g.open_group(name);
      list_datasets(child, path + "/", out);
    } catch (const qusi::InputError&) {
      out.push_back(path);
    }
  }
}

// Empty when the two files hold the same datasets with the same shapes and bitwise the same
// values (integers and bytes compared through double, exact below 2^53); otherwise the first
// difference.
std::string first_difference(const fs::path& a, const fs::path& b) {
  const File fa = File::open_read_only(a);
  const File fb = File::open_read_only(b);
  std::vector<std::string> na, nb;
  list_datasets(fa, "", na);
  list_datasets(fb, "", nb);
  if (na != nb) return "the files hold different datasets";
  for (const std::string& d : na) {
    const auto x = fa.read<double>(d);
    const auto y = fb.read<double>(d);
    if (x.shape != y.shape) return d + ": shapes differ";
    if (x.values.size() != y.values.size() ||
        (!x.values.empty() &&
         std::memcmp(x.values.data(), y.values.data(), x.values.size() * sizeof(double)) != 0)) {
      return d + ": values differ";
    }
  }
  return {};
}

class CrashConsistency : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("qusi_crash_" + std::to_string(::getpid()) + "_" + std::string(GetParam()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    case_ = dir_ / "kill.toml";
    std::ofstream(case_) << kill_case_text();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string run_args(const fs::path& out) const {
    return "run '" + case_.string() + "' --integrator " + GetParam() + " --out '" + out.string() +
           "' --quiet";
  }

  // Start `qusi run` writing to out, wait until `frames` frames are complete (read live, as a
  // SWMR reader), send the signal, and return the child's wait status.
  int run_and_kill(const fs::path& out, std::size_t frames, int signal) const {
    const pid_t pid = ::fork();
    if (pid == 0) {
      const std::string integrator = GetParam();
      ::execl(QUSI_BINARY, QUSI_BINARY, "run", case_.c_str(), "--integrator", integrator.c_str(),
              "--out", out.c_str(), "--quiet", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid) return status;  // finished before the kill
      std::size_t complete = 0;
      try {
        complete = File::open_read_only(out).open_dataset("frames/complete").rows();
      } catch (const qusi::InputError&) {
        complete = 0;  // not created yet, or its first objects not flushed yet
      }
      if (complete >= frames) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ::kill(pid, signal);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  }

  fs::path dir_, case_;
};

TEST_P(CrashConsistency, KilledRunRestartsBitwise) {
  const fs::path ref = dir_ / "ref.h5";
  const auto full = qusi::testing::run_qusi(run_args(ref));
  ASSERT_EQ(full.code, 0) << full.err;
  const auto events = File::open_read_only(ref).read<double>("events/t_s").values;
  const auto frame_t = File::open_read_only(ref).read<double>("frames/t_s").values;
  ASSERT_EQ(frame_t.size(), 141u);  // 7 s at a frame every 0.05 s, plus frame 0

  // Kill points: complete-frame counts drawn where bonds fail before and after (frames 75 to
  // 115, t = 3.7 to 5.7 s), fixed seed so a failure reproduces; the kill itself lands at
  // whatever the child is doing a few milliseconds later.
  std::mt19937 rng(20261218u + static_cast<unsigned>(std::strlen(GetParam())));
  std::uniform_int_distribution<std::size_t> when(75, 115);
  for (const int signal : {SIGKILL, SIGTERM}) {
    SCOPED_TRACE(signal == SIGKILL ? "SIGKILL" : "SIGTERM");
    const fs::path out = dir_ / (signal == SIGKILL ? "kill.h5" : "term.h5");
    const int status = run_and_kill(out, when(rng), signal);
    if (signal == SIGKILL) {
      ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "killed mid-run";
    } else {
      // SIGTERM stops the run at the end of its step with that step saved: exit code 3.
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 3) << status;
    }
    // The file opens and its last complete frame is a restart point with failures to come.
    const qusi::model::RestartPoint r = qusi::model::read_restart(out);
    ASSERT_GT(r.frame, 0);
    std::size_t before = 0, after = 0;
    for (const double t : events) (t <= r.t_s ? before : after) += 1;
    EXPECT_GT(before, 0u) << "bonds failed before the restart point t = " << r.t_s;
    EXPECT_GT(after, 0u) << "bonds fail after the restart point t = " << r.t_s;

    const auto rest =
        qusi::testing::run_qusi("run '" + case_.string() + "' --integrator " + GetParam() +
                                " --restart '" + out.string() + "' --quiet");
    ASSERT_EQ(rest.code, 0) << rest.err;
    EXPECT_EQ(first_difference(ref, out), "");
    EXPECT_FALSE(fs::exists(out.string() + ".restart-tmp"));
  }
}

// One stepper of every family: the text's scheme, multistep, Runge-Kutta-Munthe-Kaas on the
// quaternion group, Lie-group Verlet, Boost.Odeint, ARKODE adaptive ERK and ARKODE IMEX.
INSTANTIATE_TEST_SUITE_P(EveryStepperFamily, CrashConsistency,
                         ::testing::Values("text-euler", "ab3", "lie-rk4", "lie-verlet",
                                           "odeint-rk4", "arkode-erk-adaptive", "arkode-imex"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           std::string n = p.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(StorageFull, StopsBeforeAFrameThatMayNotFitAndTheFileRestartsBitwise) {
  const fs::path dir = fs::temp_directory_path() / ("qusi_full_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path case_file = dir / "kill.toml";
  std::ofstream(case_file) << kill_case_text();
  const fs::path ref = dir / "ref.h5", out = dir / "full.h5", none = dir / "none.h5";
  ASSERT_EQ(qusi::testing::run_qusi("run '" + case_file.string() + "' --out '" + ref.string() +
                                    "' --quiet")
                .code,
            0);
  // bash's ulimit -f counts 1024-byte blocks; the kernel then refuses writes past the limit
  // (EFBIG), as a full disk refuses them with ENOSPC.
  // The limit applies to qusi alone, whose stderr goes through a pipe (a file would be under
  // the limit too, and the message lost); the exit code is qusi's (PIPESTATUS).
  const auto limited = [&](int blocks, const fs::path& file) {
    const fs::path script = dir / "limited.sh";
    std::ofstream(script) << "(ulimit -f " << blocks << "; exec '" << QUSI_BINARY << "' run '"
                          << case_file.string() << "' --out '" << file.string()
                          << "' --quiet) 2>&1 | cat >'" << (dir / "err.txt").string()
                          << "'\nexit ${PIPESTATUS[0]}\n";
    const int status = std::system(("bash '" + script.string() + "'").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  // No room for the file at all: exit 3, a message naming the cause, and no file left behind.
  EXPECT_EQ(limited(0, none), 3);
  EXPECT_NE(qusi::testing::slurp(dir / "err.txt").find("File too large"), std::string::npos)
      << qusi::testing::slurp(dir / "err.txt");
  EXPECT_FALSE(fs::exists(none));
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".partial-"), std::string::npos)
        << "a private file left behind: " << entry.path();
  }
  // Room for part of the run (the reference file is several MB): exit 3, no crash, and the
  // frames written restart to the reference bit for bit.
  EXPECT_EQ(limited(2000, out), 3);
  const std::string err = qusi::testing::slurp(dir / "err.txt");
  EXPECT_NE(err.find("fewer than the"), std::string::npos) << err;
  const qusi::model::RestartPoint r = qusi::model::read_restart(out);
  EXPECT_GT(r.frame, 0);
  const auto rest = qusi::testing::run_qusi("run '" + case_file.string() + "' --restart '" +
                                            out.string() + "' --quiet");
  ASSERT_EQ(rest.code, 0) << rest.err;
  EXPECT_EQ(first_difference(ref, out), "");
  fs::remove_all(dir);
}

// A reader that polls the output from the moment the run starts (a user watching it with h5py,
// or the kill test above) never makes the run fail. HDF5 1.10 drops and retakes the file lock
// when SWMR writing starts, and a reader opening the file in that instant made the writer fail
// with "unable to lock the file" (seen once in CI); the file is now published only in SWMR mode.
// What it catches: an output that is visible under its name before SWMR writing has started.
TEST(LiveReader, PollingFromTheStartNeverStopsTheRun) {
  const fs::path dir = fs::temp_directory_path() / ("qusi_live_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path case_file = dir / "short.toml";
  std::string text = kill_case_text();
  text.replace(text.find("t_end_s = 7.0"), 13, "t_end_s = 0.2");
  std::ofstream(case_file) << text;
  // 20 starts: the unguarded window is narrow; a reader that opens without pause hit it by the
  // second start when this test was run against the old writer.
  std::size_t opened = 0;  // opens that succeeded while a run was writing, over all starts
  for (int trial = 0; trial < 20; ++trial) {
    const fs::path out = dir / ("live" + std::to_string(trial) + ".h5");
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::execl(QUSI_BINARY, QUSI_BINARY, "run", case_file.c_str(), "--out", out.c_str(), "--quiet",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) != pid) {
      try {
        File::open_read_only(out);
        ++opened;
      } catch (const qusi::InputError&) {
        // not there yet, or not readable yet: poll again at once
      }
    }
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "trial " << trial;
  }
  EXPECT_GT(opened, 0u) << "the reader never saw a run's file: the test tested nothing";
  fs::remove_all(dir);
}

}  // namespace
