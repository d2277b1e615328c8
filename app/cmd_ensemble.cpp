// qusi ensemble SPEC.toml --out DIR [--member N] [--dry-run] [--overwrite] [--threads N]
//                [--no-plots] [--quiet]: run an ensemble (docs/ensembles.md), under MPI when
// started by an MPI launcher. Members are spread over the ranks round-robin (member i on rank
// i mod K); seed s's element file is made by rank s mod K before a barrier; rank 0 gathers the
// result rows and writes DIR/ensemble.json and DIR/ensemble.md, then draws the plots
// (/usr/bin/python3 -m qusi ensemble-plots DIR) once MPI is finalised (no fork under MPI).
// MPI is initialised here only, and only when a launcher started the process: every other
// command, and this one without mpirun, never touches MPI.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.hpp"
#include "app/ensemble.hpp"
#include "app/exit_codes.hpp"
#include "core/model/errors.hpp"
#include "core/model/parallel.hpp"

#ifdef QUSI_HAVE_MPI
// The C API only: mpi.h would otherwise pull in the deprecated C++ bindings, which need
// libmpi_cxx (OpenMPI) at link time.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

#ifndef QUSI_PYTHON_DIR
#error "QUSI_PYTHON_DIR must name the source tree's python/ directory (app/CMakeLists.txt)"
#endif

namespace qusi::app {
namespace {

namespace fs = std::filesystem;
namespace ens = ensemble;

constexpr const char* kPython = "/usr/bin/python3";  // Debian's, with h5py and matplotlib

struct EnsembleArgs {
  std::string spec, out;
  int member = -1;
  int threads = 0;
  bool dry_run = false, overwrite = false, no_plots = false, quiet = false;
};

// The size of the job when an MPI launcher (mpirun, mpiexec, srun) started this process, from
// the environment the launchers set (OpenMPI, PMIx, PMI-1/2 as srun and MPICH's hydra set it);
// 0 when none did.
int launcher_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') {
      return std::max(1, std::atoi(v));
    }
  }
  // PMIx (srun --mpi=pmix) may set only the rank.
  if (std::getenv("PMIX_RANK") != nullptr) return 1;
  return 0;
}

// MPI_COMM_WORLD when a launcher started the process, otherwise one rank without MPI.
class Comm {
 public:
  explicit Comm(bool use_mpi) {
    if (!use_mpi) return;
#ifdef QUSI_HAVE_MPI
    MPI_Init(nullptr, nullptr);
    mpi_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local);
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_free(&local);
#else
    if (launcher_size() > 1) {
      throw InputError(
          "this qusi was built without MPI (QUSI_MPI=OFF), but an MPI launcher started " +
          std::to_string(launcher_size()) +
          " copies of it, which would all run every member; allowed: run `qusi ensemble` "
          "without mpirun (members one after another), or build with QUSI_MPI=ON");
    }
#endif
  }
  ~Comm() {
    finalize();
  }
  Comm(const Comm&) = delete;
  Comm& operator=(const Comm&) = delete;

  int rank() const {
    return rank_;
  }
  int size() const {
    return size_;
  }
  int local_size() const {
    return local_size_;
  }
  bool mpi() const {
    return mpi_;
  }

  void barrier() const {
#ifdef QUSI_HAVE_MPI
    if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
#endif
  }
  int max(int v) const {
#ifdef QUSI_HAVE_MPI
    if (mpi_) {
      int out = v;
      MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
      return out;
    }
#endif
    return v;
  }
  /// Every rank's text, on rank 0 in rank order; empty elsewhere.
  std::vector<std::string> gather(const std::string& text) const {
#ifdef QUSI_HAVE_MPI
    if (mpi_) {
      int n = static_cast<int>(text.size());
      std::vector<int> sizes(static_cast<std::size_t>(size_)), offsets(sizes.size());
      MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
      int total = 0;
      for (std::size_t r = 0; r < sizes.size(); ++r) {
        offsets[r] = total;
        total += sizes[r];
      }
      std::string all(rank_ == 0 ? static_cast<std::size_t>(total) : 0, '\0');
      MPI_Gatherv(text.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0,
                  MPI_COMM_WORLD);
      std::vector<std::string> out;
      if (rank_ == 0) {
        for (std::size_t r = 0; r < sizes.size(); ++r)
          out.push_back(
              all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(sizes[r])));
      }
      return out;
    }
#endif
    return {text};
  }
  /// Ends every rank of the job (MPI_Abort); nothing without MPI.
  void abort(int code) const {
#ifdef QUSI_HAVE_MPI
    if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
#else
    (void)code;
#endif
  }
  void finalize() {
#ifdef QUSI_HAVE_MPI
    if (mpi_) MPI_Finalize();
#endif
    mpi_ = false;
  }

 private:
  bool mpi_ = false;
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

std::string python_dir() {
  const char* env = std::getenv("QUSI_PYTHON_DIR");
  return (env != nullptr && *env != '\0') ? std::string(env) : std::string(QUSI_PYTHON_DIR);
}

// Runs /usr/bin/python3 ARGS with the source tree's python/ on PYTHONPATH; the exit status, or
// -1 when it could not be started.
int run_python(std::vector<std::string> args) {
  std::string path = python_dir();
  if (const char* old = std::getenv("PYTHONPATH"); old != nullptr && *old != '\0')
    path += std::string(":") + old;
  args.insert(args.begin(), kPython);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    setenv("MPLBACKEND", "Agg", 1);
    execv(kPython, argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The plots are for people: a missing interpreter or matplotlib, or a failing script, is a
// warning and leaves the exit code to the members.
void draw_plots(const fs::path& out, bool quiet) {
  if (access(kPython, X_OK) != 0) {
    std::cerr << "qusi: warning: no plots: " << kPython
              << " is missing (install python3, python3-matplotlib, python3-h5py, "
                 "python3-numpy; scripts/install-deps.sh)\n";
    return;
  }
  if (run_python({"-c", "import matplotlib, h5py, numpy"}) != 0) {
    std::cerr << "qusi: warning: no plots: " << kPython
              << " cannot import matplotlib, h5py and numpy (install python3-matplotlib "
                 "python3-h5py python3-numpy; scripts/install-deps.sh)\n";
    return;
  }
  std::vector<std::string> args = {"-m", "qusi", "ensemble-plots", out.string()};
  if (quiet) args.emplace_back("--quiet");
  const int code = run_python(args);
  if (code != 0) {
    std::cerr << "qusi: warning: the ensemble plots failed (" << kPython
              << " -m qusi ensemble-plots " << out.string() << " exited with " << code
              << "); the runs and the summary are complete\n";
  }
}

// Without --overwrite, anything the run would write that exists already is refused before
// anything is written (as qusi run refuses an existing output file).
void check_outputs(const fs::path& out, const std::vector<ens::Member>& members, int only,
                   bool overwrite) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw InputError("--out " + out.string() +
                     ": exists and is not a folder; allowed: a folder "
                     "(created if missing)");
  }
  if (overwrite) return;
  std::vector<fs::path> targets;
  if (only < 0) targets.push_back(out / "ensemble.json");
  for (const ens::Member& m : members) {
    if (only >= 0 && m.index != only) continue;
    const fs::path d = ens::member_dir(out, m.index, static_cast<int>(members.size()));
    targets.push_back(d / "run.h5");
    targets.push_back(d / "result.json");
  }
  for (const fs::path& p : targets) {
    if (fs::exists(p, ec)) {
      throw InputError(p.string() +
                       " exists (an earlier run of this ensemble); allowed: "
                       "--overwrite to replace it, or another --out");
    }
  }
}

int run_ensemble(const EnsembleArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool alone = a.member >= 0;
  // One member alone never needs MPI; under a launcher every copy would run it into one file.
  if (alone && launcher_size() > 1) {
    throw InputError("--member " + std::to_string(a.member) +
                     " runs one member on one process, "
                     "but an MPI launcher started " +
                     std::to_string(launcher_size()) +
                     " copies; allowed: --member without mpirun, or mpirun without --member");
  }
  Comm comm(!alone && !a.dry_run && launcher_size() > 0);
  const int rank = comm.rank();
  bool started = false;  // past the checks every rank makes alike
  try {
    // Threads per rank: --threads, else OMP_NUM_THREADS, else the cores shared by this node's
    // ranks. The output does not depend on it (docs/cli.md, qusi run --threads).
    if (a.threads > 0) {
      model::set_thread_count(a.threads);
    } else if (std::getenv("OMP_NUM_THREADS") == nullptr) {
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      model::set_thread_count(std::max(1, cores / std::max(1, comm.local_size())));
    }
    const ens::EnsembleSpec spec = ens::read_ensemble_spec(a.spec);
    const std::vector<ens::Member> members = ens::enumerate_members(spec);
    const int count = static_cast<int>(members.size());
    if (alone && a.member >= count) {
      throw InputError("--member " + std::to_string(a.member) + ": the ensemble has " +
                       std::to_string(count) + " members; allowed: 0 to " +
                       std::to_string(count - 1) + " (qusi ensemble SPEC --dry-run lists them)");
    }
    if (a.dry_run) {
      std::cout << ens::member_table(spec, members);
      return kOk;
    }
    const fs::path out(a.out);
    check_outputs(out, members, a.member, a.overwrite);
    // Nobody writes before every rank has checked.
    comm.barrier();
    started = true;
    fs::create_directories(out);

    // Element files, one per seed: seed number s (in [mesh] seeds order) by rank s mod K, then
    // a barrier, so that no member reads a mesh another rank is still writing.
    if (spec.mesh) {
      for (std::size_t s = 0; s < spec.mesh->seeds.size(); ++s) {
        const std::uint64_t seed = spec.mesh->seeds[s];
        if (alone ? members[static_cast<std::size_t>(a.member)].seed != seed
                  : static_cast<int>(s % static_cast<std::size_t>(comm.size())) != rank) {
          continue;
        }
        if (!a.quiet) {
          std::cerr << "qusi ensemble: rank " << rank << ": meshing seed " << seed << "\n";
        }
        if (auto err = ens::make_seed_mesh(spec, seed, out)) {
          std::cerr << "qusi: warning: seed " << seed << ": " << *err << "\n";
        }
      }
      comm.barrier();
    }

    ens::MemberOptions mo;
    mo.overwrite = a.overwrite;
    mo.rank = rank;
    std::string rows;
    int local_failed = 0;
    bool stopped = false;  // a member was interrupted (Ctrl-C, a batch system's SIGTERM)
    for (const ens::Member& m : members) {
      if (alone ? m.index != a.member : m.index % comm.size() != rank) continue;
      // After an interrupt the rank's other members are not started, but still get their row,
      // so that the summary (written when the ranks meet) says what is missing.
      const ens::MemberResult r =
          stopped ? ens::not_run(m, out, count, rank,
                                 "not run: the ensemble was interrupted by a signal before this "
                                 "member started")
                  : ens::run_member(spec, m, out, count, mo);
      stopped = stopped || r.interrupted;
      local_failed += r.exit_status != 0 ? 1 : 0;
      if (!a.quiet) {
        std::cerr << "qusi ensemble: rank " << rank << ": member " << m.index << " "
                  << (r.exit_status == 0 ? "ok"
                                         : "FAILED (exit " + std::to_string(r.exit_status) + ")")
                  << " in " << std::setprecision(3) << r.wall_s << " s"
                  << (r.error ? ": " + *r.error : std::string()) << "\n";
      }
      rows += ens::result_json(r) + "\n";
    }
    const std::vector<std::string> gathered = comm.gather(rows);
    const int any_failed = comm.max(local_failed > 0 ? 1 : 0);
    const int ranks = comm.size();
    comm.finalize();
    if (rank != 0) return any_failed ? kChecksFailed : kOk;

    std::vector<ens::MemberResult> results;
    for (const std::string& part : gathered) {
      std::size_t at = 0;
      while (at < part.size()) {
        const std::size_t end = part.find('\n', at);
        results.push_back(ens::result_from_json(std::string_view(part).substr(at, end - at)));
        at = end + 1;
      }
    }
    std::sort(results.begin(), results.end(),
              [](const auto& x, const auto& y) { return x.index < y.index; });
    int failed = 0;
    for (const ens::MemberResult& r : results) failed += r.exit_status != 0 ? 1 : 0;
    if (alone) {
      const fs::path d = ens::member_dir(out, a.member, count);
      if (!a.quiet) {
        std::cout << "member " << a.member << ": exit status " << results.front().exit_status
                  << "; " << (d / "run.h5").string() << ", " << (d / "log.txt").string() << ", "
                  << (d / "result.json").string() << "\n";
      }
      return failed > 0 ? kChecksFailed : kOk;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ens::write_summary(spec, results, out, ranks, wall);
    if (!a.quiet) {
      std::cout << "ensemble " << spec.name << ": " << results.size() << " members on " << ranks
                << " rank(s) in " << std::setprecision(3) << wall << " s; " << failed
                << " failed\n  summary " << (out / "ensemble.json").string() << ", "
                << (out / "ensemble.md").string() << "\n";
    }
    for (const ens::MemberResult& r : results) {
      if (r.exit_status != 0) {
        std::cerr << "qusi: member " << r.index << " failed (exit status " << r.exit_status
                  << "): " << r.error.value_or("") << "\n";
      }
    }
    if (!a.no_plots) draw_plots(out, a.quiet);
    return failed > 0 ? kChecksFailed : kOk;
  } catch (const std::exception& e) {
    // A failure on one rank after the start (a folder that cannot be written) would leave the
    // others waiting at the next barrier for ever: end the whole job instead.
    if (started && comm.mpi()) {
      std::cerr << "qusi: error on rank " << rank << ": " << e.what() << "; aborting the job\n";
      comm.abort(kInternalError);
    }
    // Before the start every rank meets the same bad input; rank 0 alone reports it.
    if (rank != 0)
      return dynamic_cast<const InputError*>(&e) != nullptr ? kBadInput : kInternalError;
    throw;
  }
}

}  // namespace

void register_ensemble(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<EnsembleArgs>();
  CLI::App* sub = app.add_subcommand(
      "ensemble",
      "Run an ensemble: one case with changed keys and regenerated element sets per seed, over "
      "MPI ranks when started by mpirun/srun (docs/ensembles.md)");
  sub->add_option("SPEC", args->spec, "Ensemble spec (TOML, docs/ensembles.md)")->required();
  sub->add_option("--out", args->out, "Output folder (created)");
  sub->add_option("--member", args->member,
                  "Run only this member (0-based, see --dry-run), without MPI")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--dry-run", args->dry_run, "Print the member table and exit; writes nothing");
  sub->add_flag("--overwrite", args->overwrite, "Replace the outputs of an earlier run");
  sub->add_option("--threads", args->threads,
                  "Threads per member run (default: OMP_NUM_THREADS, else the node's cores over "
                  "its ranks); results are bitwise the same for any count")
      ->check(CLI::Range(1, 1024));
  sub->add_flag("--no-plots", args->no_plots, "Do not draw DIR/plots/*.png");
  sub->add_flag("--quiet", args->quiet, "No progress lines or summary");
  sub->footer(std::string(kExitCodeHelp) +
              "\nqusi ensemble: 4 also when any member failed (each row of DIR/ensemble.json has "
              "the member's own exit status and error).");
  sub->callback([args, &commands] {
    commands.action = [args] {
      if (!args->dry_run && args->out.empty()) {
        throw InputError("qusi ensemble: --out DIR is required (except with --dry-run)");
      }
      return run_ensemble(*args);
    };
  });
}

}  // namespace qusi::app
