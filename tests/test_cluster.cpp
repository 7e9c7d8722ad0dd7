// Campaigns across machines. Slurm job arrays (app/slurm.hpp): the array script's tasks,
// executed one by one as Slurm would (SLURM_ARRAY_TASK_ID set; no slurmctld, which cannot
// be started in CI), give the bytes of the local runner; a task killed and resubmitted
// completes its run; the script quotes every path, so a folder name never reaches the
// shell as code. MPI ranks (app/mpi_runner.hpp, when built with MPI): mpirun -n 3 gives
// the same bytes, and a rank killed mid-campaign, then a rerun, completes the campaign;
// the same for a calibration, whose evaluations the ranks run.
#include "cli.hpp"
#include "lab_fixtures.hpp"
#include "app/slurm.hpp"

#include <catch2/catch.hpp>

#include <signal.h>

#include <chrono>
#include <thread>

using namespace granlab;
using namespace granlab::test;
namespace fs = std::filesystem;

namespace {

Json summary_less_timings(const fs::path& run) {
  Json s = read_json_file((run / "summary.json").string());
  s.erase("wall_seconds");
  s.erase("phase_seconds");
  return s;
}

// The campaign of both cases: four short runs of the lab tests' specimen (two seeds, two
// strains), checkpointed every 500 steps, and its runs' names.
Json four_runs() {
  Json c = small_run(R"({"type": "shear", "path": "triaxial_compression", "inertial_number": 0.005, "axial_strain": 0.01})");
  c["sweep"] = {{"/specimen/seed", {5, 6}}, {"/stages/3/axial_strain", {0.006, 0.01}}};
  c["output"]["checkpoint_every"] = {{"steps", 500}};
  return c;
}
// in the campaign's order (the array's task indices)
const std::vector<std::string> kFourRuns = {"seed=5_axial_strain=0.006", "seed=6_axial_strain=0.006",
                                            "seed=5_axial_strain=0.01", "seed=6_axial_strain=0.01"};

// Starts `bash SCRIPT` as Slurm starts array task `task` on one CPU (through env(1): no shell).
pid_t start_array_task(const fs::path& script, long task, const fs::path& cwd, const fs::path& log) {
  return start_program({"env", "SLURM_ARRAY_TASK_ID=" + std::to_string(task), "SLURM_CPUS_PER_TASK=1", "bash", script.string()},
                       cwd, log, log);
}

// A scratch folder holding the four-run campaign (c.json) and its runs by the local runner (local/).
fs::path with_local_reference(const std::string& name) {
  const fs::path d = scratch("cluster", name);
  std::ofstream(d / "c.json") << four_runs().dump(1);
  const CliResult local = granlab_cli({"run", "c.json", "-o", "local", "-q", "-t", "2"}, d);
  REQUIRE(local.status == 0);
  return d;
}

void same_bytes_as_local(const fs::path& d, const fs::path& other) {
  for (const std::string& r : kFourRuns) {
    INFO(r);
    REQUIRE(fs::exists(other / r / "summary.json"));
    CHECK(read_text(other / r / "macro.csv") == read_text(d / "local" / r / "macro.csv"));
    CHECK(summary_less_timings(other / r) == summary_less_timings(d / "local" / r));
  }
}

int wait_status(pid_t pid) {
  int raw = 0;
  waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

}  // namespace

TEST_CASE("shell_quoted makes one bash word of any string", "[slurm]") {
  CHECK(shell_quoted("plain") == "'plain'");
  CHECK(shell_quoted("it's") == "'it'\\''s'");
  CHECK(shell_quoted("") == "''");
}

TEST_CASE("a Slurm array's tasks, run one by one as Slurm would, give the local runner's bytes, and a killed task resubmitted completes its run",
          "[slurm][campaign]") {
  const fs::path d = with_local_reference("slurm");

  // a folder name that would run commands if it reached a shell unquoted
  const std::string name = "arr it's $(touch PWNED) `touch PWNED2`";
  const CliResult w = granlab_cli({"run", "c.json", "-o", name, "--slurm", "--cpus-per-task", "1"}, d);
  REQUIRE(w.status == 0);
  CAPTURE(w.out, w.err);
  CHECK(w.out.find("'sbatch' '--job-name=granlab-c' '--array=0-3' '--cpus-per-task=1'") == 0);
  const fs::path script = d / name / "slurm" / "array.sh";
  REQUIRE(fs::exists(script));
  CHECK((fs::status(script).permissions() & fs::perms::owner_exec) != fs::perms::none);

  // task 2 killed mid-run (its run left incomplete, never complete-looking), then all four
  // tasks in turn, task 2 resubmitted
  const std::vector<std::string>& names = kFourRuns;
  const pid_t victim = start_array_task(script, 2, d, d / "task2_killed.log");
  // killed once it has written its first checkpoint (mid-run, thousands of steps to go),
  // not after a fixed delay: on an idle machine the short run finished within 700 ms
  const fs::path checkpoint = d / name / (names[2] + ".partial") / "checkpoint.bin";
  for (int k = 0; k < 4000 && !fs::exists(checkpoint); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(fs::exists(checkpoint));
  kill(victim, SIGKILL);
  wait_status(victim);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // granlab, exec'd by bash, is the victim itself
  CHECK_FALSE(fs::exists(d / name / names[2] / "summary.json"));
  for (long k = 0; k < 4; ++k) {
    const fs::path log = d / ("task" + std::to_string(k) + ".log");
    const int rc = wait_status(start_array_task(script, k, d, log));
    INFO("task " << k << ": " << read_text(log));
    CHECK(rc == 0);
  }
  same_bytes_as_local(d, d / name);
  CHECK_FALSE(fs::exists(d / "PWNED"));
  CHECK_FALSE(fs::exists(d / "PWNED2"));

  // the array done, the local runner finds nothing to do; a task beyond the array is bad input
  const CliResult again = granlab_cli({"run", "c.json", "-o", name, "-q"}, d);
  CHECK(again.status == 0);
  for (const std::string& r : names) CHECK(again.err.find(r + " is complete, skipped") != std::string::npos);
  const CliResult beyond = granlab_cli({"run", "c.json", "-o", name, "--task", "4"}, d);
  CHECK(beyond.status == 2);
  CHECK(beyond.err.find("--task") != std::string::npos);
  // outside an array the script refuses to start
  const int bare = wait_status(start_program({"env", "-u", "SLURM_ARRAY_TASK_ID", "bash", script.string()}, d, d / "bare.log", d / "bare.log"));
  CHECK(bare != 0);
}

#ifdef GRANLAB_TEST_MPIEXEC
// The pids of granlab processes that are MPI rank `rank` (from their environment).
std::vector<pid_t> ranks_named(int rank) {
  std::vector<pid_t> out;
  const std::string want = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string env = read_text(e.path() / "environ"), cmd = read_text(e.path() / "cmdline");
    if (cmd.find("granlab") == std::string::npos || cmd.find("mpirun") != std::string::npos) continue;
    size_t at = 0;
    for (size_t k = 0; k <= env.size(); ++k)
      if (k == env.size() || env[k] == '\0') {
        if (env.compare(at, k - at, want) == 0) out.push_back(std::stoi(pid));
        at = k + 1;
      }
  }
  return out;
}

TEST_CASE("mpirun -n 3 spreads a campaign over its ranks with the local runner's bytes, and a rank killed then a rerun completes it",
          "[mpi][campaign]") {
  const fs::path d = with_local_reference("mpi");
  if (geteuid() == 0) setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1), setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const std::vector<std::string> mpirun = {GRANLAB_TEST_MPIEXEC, "--oversubscribe", "-n", "3", GRANLAB_BINARY,
                                           "run", "c.json", "-q", "-t", "1", "-o"};
  auto with_output = [&](const std::string& out) {
    std::vector<std::string> a = mpirun;
    a.push_back(out);
    return a;
  };
  {
    const int rc = wait_status(start_program(with_output("mpi"), d, d / "mpi.log", d / "mpi.log"));
    INFO(read_text(d / "mpi.log"));
    REQUIRE(rc == 0);
    same_bytes_as_local(d, d / "mpi");
  }
  // rank 1 SIGKILLed once a run is under way: the job ends, no run looks complete that is not
  const pid_t job = start_program(with_output("killed"), d, d / "killed.log", d / "killed.log");
  std::vector<pid_t> victims;
  for (int k = 0; k < 400 && victims.empty(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    if (fs::exists(d / "killed")) victims = ranks_named(1);
  }
  REQUIRE_FALSE(victims.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (pid_t v : victims) kill(v, SIGKILL);
  const int killed = wait_status(job);
  INFO(read_text(d / "killed.log"));
  CHECK(killed != 0);
  for (const std::string& r : kFourRuns)
    if (fs::exists(d / "killed" / r / "summary.json")) CHECK(read_text(d / "killed" / r / "macro.csv") == read_text(d / "local" / r / "macro.csv"));
  const int rc = wait_status(start_program(with_output("killed"), d, d / "rerun.log", d / "rerun.log"));
  INFO(read_text(d / "rerun.log"));
  REQUIRE(rc == 0);
  same_bytes_as_local(d, d / "killed");
}

TEST_CASE("mpirun -n 3 with bad input exits 2 with one message, writing nothing", "[mpi][campaign]") {
  // rank 0 alone reads the campaign; the workers wait for orders and are ended with it
  const fs::path d = scratch("cluster", "mpi_bad");
  std::ofstream(d / "bad.json") << R"({"material": 3})";
  if (geteuid() == 0) setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1), setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const int rc = wait_status(start_program({GRANLAB_TEST_MPIEXEC, "--oversubscribe", "-n", "3", GRANLAB_BINARY, "run",
                                            "bad.json", "-q", "-t", "1", "-o", "out"},
                                           d, d / "bad.log", d / "bad.log"));
  const std::string log = read_text(d / "bad.log");
  INFO(log);
  CHECK(rc == 2);
  size_t said = 0;
  for (size_t at = log.find("granlab: bad input: /material"); at != std::string::npos; at = log.find("granlab: bad input: /material", at + 1)) ++said;
  CHECK(said == 1);
  CHECK_FALSE(fs::exists(d / "out"));
}

TEST_CASE("mpirun -n 3 granlab calibrate hands its evaluations to the ranks with the local calibration's bytes, and a rank killed then a rerun gives them too",
          "[mpi][calibrate]") {
  const fs::path d = scratch("cluster", "mpi_calibrate");
  const fs::path data = fs::path(GRANLAB_TEST_DATA) / "calibration";
  for (const char* f : {"control.csv", "control_programme.csv", "model.json"}) fs::copy(data / f, d / f);
  // the control calibration, cut short: three evaluations of the fit, one noise seed, one candidate
  Json cal = read_json_file((data / "control.json").string());
  cal["fit"]["max_evaluations"] = 3;
  cal["model"]["noise_seeds"] = {6};
  cal["effects"].erase("platen_friction");
  std::ofstream(d / "small.json") << cal.dump(1);
  REQUIRE(granlab_cli({"calibrate", "small.json", "-o", "local", "-t", "2", "--no-plots"}, d).status == 0);
  const std::string local = read_text(d / "local" / "calibration.json");
  if (geteuid() == 0) setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1), setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  auto mpirun = [&](const std::string& out) {
    return std::vector<std::string>{GRANLAB_TEST_MPIEXEC, "--oversubscribe", "-n", "3", GRANLAB_BINARY, "calibrate",
                                    "small.json", "-o", out, "-t", "1", "--no-plots"};
  };
  {
    const int rc = wait_status(start_program(mpirun("mpi"), d, d / "mpi.log", d / "mpi.log"));
    INFO(read_text(d / "mpi.log"));
    REQUIRE(rc == 0);
    CHECK(read_text(d / "mpi" / "calibration.json") == local);
  }
  // rank 1 SIGKILLed once some evaluations are cached: the job ends; the rerun reuses the
  // cache and writes the same calibration
  const pid_t job = start_program(mpirun("killed"), d, d / "killed.log", d / "killed.log");
  std::vector<pid_t> victims;
  auto cached = [&] {
    long n = 0;
    if (fs::exists(d / "killed" / "runs"))
      for (const auto& e : fs::directory_iterator(d / "killed" / "runs")) n += fs::exists(e.path() / "summary.json");
    return n;
  };
  for (int k = 0; k < 800 && victims.empty(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    if (cached() >= 2) victims = ranks_named(1);
  }
  REQUIRE_FALSE(victims.empty());
  for (pid_t v : victims) kill(v, SIGKILL);
  const int killed = wait_status(job);
  INFO(read_text(d / "killed.log"));
  CHECK(killed != 0);
  CHECK_FALSE(fs::exists(d / "killed" / "calibration.json"));
  const int rc = wait_status(start_program(mpirun("killed"), d, d / "rerun.log", d / "rerun.log"));
  INFO(read_text(d / "rerun.log"));
  REQUIRE(rc == 0);
  CHECK(read_text(d / "killed" / "calibration.json") == local);
}
#endif
