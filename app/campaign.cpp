#include "campaign.hpp"

#include "../lab/stages.hpp"
#include "output_folder.hpp"
#include "run_folder.hpp"

#include <fnmatch.h>
#include <omp.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <new>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

namespace granlab {

namespace fs = std::filesystem;

namespace {

std::atomic<int> runner_stop{0};  // the signal that asked the runner to stop (0: none)

// A swept key or value as it stands in a run's name: letters, digits, '.', '-' and '_'
// stay, every other byte becomes '_' (so a name is safe in any file system and shell).
std::string safe_label(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_')) c = '_';
  return s;
}

std::string value_label(const Json& v) { return safe_label(v.is_string() ? v.get<std::string>() : v.dump()); }

// A run is complete when granlab wrote its folder, its files match their manifest and it
// ran the same config, its name and description aside (labels that reach nothing the run
// computes: a campaign renamed, or its description edited, keeps its hours of runs).
// Otherwise `why` says what is wrong with a folder that is there.
bool run_complete(const fs::path& dir, const Json& config, std::string& why) {
  why.clear();
  if (!fs::exists(dir)) return false;
  if (!written_by_granlab(dir)) {
    why = "was not written by granlab";
    return false;
  }
  why = check_manifest(dir);
  if (!why.empty()) return false;
  try {
    std::ifstream in(dir / "config.json");
    Json ran = Json::parse(in), wanted = config;
    for (const char* label : {"name", "description"}) ran.erase(label), wanted.erase(label);
    if (ran == wanted) return true;
  } catch (...) {
  }
  why = "ran another config";
  return false;
}

// The key of a run's preparation: its config less the shear stage (the last) and what
// does not reach the specimen before it (names, frames, checkpoints); empty when the run
// has no shear stage last.
std::string preparation_key(const CampaignRun& r) {
  if (r.def.stages.empty() || !std::holds_alternative<ShearDef>(r.def.stages.back())) return {};
  Json c = r.config;
  for (const char* k : {"name", "description", "sweep"}) c.erase(k);
  c["stages"].erase(c["stages"].size() - 1);
  if (c.contains("output")) {
    const Json every = c["output"].value("record_every", Json(OutputDef{}.record_every));
    c["output"] = {{"record_every", every}};
  }
  return text_hash(c.dump());
}

// Runs the tasks, `jobs` at a time: in this process one after the other when
// `in_process`, else one forked process each (always forked when the campaign forks at
// all: a process forked after its parent ran OpenMP threads can hang in them). A SIGTERM or SIGINT to the runner is passed on to its
// processes, which stop with a checkpoint; the runner waits for them and starts no more.
// A task that was stopped (kInterruptedStatus: the signal reached its run, or its
// process alone) also ends the campaign: no task starts after it. Returns the worst status.
int run_pool(const std::vector<std::function<int()>>& tasks, int jobs, bool in_process, std::atomic<int>* active) {
  int status = 0;
  if (in_process) {
    for (const auto& t : tasks)
      if ((status = std::max(status, t())) >= kInterruptedStatus) break;
    return status;
  }
  size_t next = 0;
  int running = 0;
  std::fflush(nullptr);
  const pid_t runner = getpid();
  std::set<pid_t> children;
  runner_stop.store(0);
  struct sigaction a {}, old_term {}, old_int {};
  a.sa_handler = [](int signo) { runner_stop.store(signo); };
  sigemptyset(&a.sa_mask);
  sigaction(SIGTERM, &a, &old_term);
  sigaction(SIGINT, &a, &old_int);
  bool passed_on = false;
  auto may_start = [&] { return next < tasks.size() && runner_stop.load() == 0 && status < kInterruptedStatus; };
  while (may_start() || running > 0) {
    if (runner_stop.load() != 0 && !passed_on) {
      for (pid_t c : children) kill(c, SIGTERM);
      passed_on = true;
    }
    while (running < jobs && may_start()) {
      const std::function<int()>& task = tasks[next++];
      active->fetch_add(1);
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("cannot start a process for a run");
      if (pid == 0) {
        sigaction(SIGTERM, &old_term, nullptr);
        sigaction(SIGINT, &old_int, nullptr);
        // a run dies with its runner, however the runner ends
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != runner) _exit(1);
        const int rc = task();
        std::fflush(nullptr);
        _exit(rc);
      }
      ++running;
      children.insert(pid);
    }
    int wstatus = 0;
    const pid_t done = wait(&wstatus);
    if (done > 0) {
      children.erase(done);
      --running;
      active->fetch_sub(1);
      status = std::max(status, WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 1);
    }
  }
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGINT, &old_int, nullptr);
  return runner_stop.load() != 0 ? std::max(status, kInterruptedStatus) : status;
}

}  // namespace

std::vector<CampaignRun> expand_campaign(const Json& campaign) {
  if (!campaign.is_object()) throw ConfigError("", "expected a JSON object");
  Json base = campaign;
  std::vector<std::pair<std::string, std::vector<Json>>> axes;
  if (campaign.contains("sweep")) {
    const JsonNode sweep(campaign.at("sweep"), "/sweep");
    sweep.expect_object();
    for (auto it = sweep.json().begin(); it != sweep.json().end(); ++it) {
      const JsonNode values(it.value(), sweep.child_path(it.key()));
      if (values.expect_array() == 0) values.fail("expected a non-empty list of values");
      Json::json_pointer ptr;
      try {
        ptr = Json::json_pointer(it.key());
      } catch (const std::exception&) {
        throw ConfigError(sweep.child_path(it.key()), "not a JSON pointer (e.g. /stages/3/b)");
      }
      if (it.key().rfind("/sweep", 0) == 0) throw ConfigError(sweep.child_path(it.key()), "cannot sweep the sweep");
      if (!campaign.contains(ptr)) throw ConfigError(sweep.child_path(it.key()), "points to nothing in the campaign (set a default value there)");
      axes.emplace_back(it.key(), std::vector<Json>(values.json().begin(), values.json().end()));
    }
    base.erase("sweep");
  }
  std::vector<CampaignRun> runs;
  std::vector<size_t> index(axes.size(), 0);
  for (;;) {
    CampaignRun r;
    r.config = base;
    std::string name;
    for (size_t a = 0; a < axes.size(); ++a) {
      const Json& v = axes[a].second[index[a]];
      r.config[Json::json_pointer(axes[a].first)] = v;
      const std::string key = safe_label(axes[a].first.substr(axes[a].first.rfind('/') + 1));
      name += (name.empty() ? "" : "_") + key + "=" + value_label(v);
    }
    r.name = name.empty() ? "run" : name;
    // ".partial" and ".failed" must still fit a file system's 255-byte name
    if (r.name.size() > 200)
      throw ConfigError("/sweep", "the run name " + r.name.substr(0, 40) + "... is longer than 200 characters: shorten the swept keys or values");
    try {
      r.def = read_run(r.config);
    } catch (const ConfigError& e) {
      if (axes.empty()) throw;
      throw ConfigError(e.path, e.detail + " (in run " + r.name + ")");
    }
    runs.push_back(std::move(r));
    size_t a = 0;
    for (; a < axes.size(); ++a) {
      if (++index[a] < axes[a].second.size()) break;
      index[a] = 0;
    }
    if (a == axes.size()) break;
  }
  std::map<std::string, int> seen;
  for (const CampaignRun& r : runs)
    if (seen[r.name]++) throw ConfigError("/sweep", "two runs share the name " + r.name + " (repeated values?)");
  return runs;
}

namespace {

// The runs of `chosen` not complete in DIR (all with --force); `log`: a line per run skipped.
std::vector<const CampaignRun*> runs_to_do(const std::vector<const CampaignRun*>& chosen, const std::string& dir,
                                           const CampaignOptions& opt, bool log) {
  std::vector<const CampaignRun*> todo;
  for (const CampaignRun* rp : chosen) {
    const CampaignRun& r = *rp;
    std::string why;
    if (!opt.force && run_complete(fs::path(dir) / r.name, r.config, why)) {
      if (log && opt.log_runs) std::fprintf(stderr, "granlab: %s is complete, skipped\n", r.name.c_str());
      continue;
    }
    if (why == "was not written by granlab")
      throw std::runtime_error((fs::path(dir) / r.name).string() + " " + why + ": left as it is (move it away)");
    if (log && !why.empty()) std::fprintf(stderr, "granlab: %s %s: run again\n", r.name.c_str(), why.c_str());
    todo.push_back(&r);
  }
  return todo;
}

// The runs to do grouped by their preparation's key (runs without a key left out).
std::map<std::string, std::vector<const CampaignRun*>> preparation_groups(const std::vector<const CampaignRun*>& todo,
                                                                         const CampaignOptions& opt) {
  std::map<std::string, std::vector<const CampaignRun*>> groups;
  if (!opt.share_preparation) return groups;
  for (const CampaignRun* r : todo) {
    const std::string key = preparation_key(*r);
    if (!key.empty()) groups[key].push_back(r);
  }
  return groups;
}

// Prepares `first`'s specimen into p for the `sharing` runs that start from it; 0, or 1
// with the reason printed.
int prepare_logged(const CampaignRun& first, const PreparedSpecimen& p, size_t sharing, const std::function<void()>& tick) {
  try {
    prepare_to_folder(first.def, first.config, p, tick);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\ngranlab: the preparation shared by %zu runs (%s) failed: %s\n", sharing, first.name.c_str(), e.what());
    return 1;
  }
}

}  // namespace

std::vector<size_t> shared_preparations(const std::vector<CampaignRun>& runs, const std::string& dir,
                                        const CampaignOptions& opt) {
  std::vector<const CampaignRun*> all;
  for (const CampaignRun& r : runs) all.push_back(&r);
  std::vector<size_t> leaders;
  for (const auto& [key, members] : preparation_groups(runs_to_do(all, dir, opt, false), opt))
    if ((members.size() >= 2 || opt.keep_preparations) && !fs::exists(fs::path(dir) / ".prepared" / key / kPreparedFile))
      leaders.push_back(static_cast<size_t>(members.front() - runs.data()));
  std::sort(leaders.begin(), leaders.end());
  return leaders;
}

std::vector<CampaignRun> runs_matching(const std::vector<CampaignRun>& runs, const std::vector<std::string>& patterns) {
  std::vector<CampaignRun> out;
  for (const std::string& p : patterns) {
    bool any = false;
    for (const CampaignRun& r : runs) any = any || fnmatch(p.c_str(), r.name.c_str(), 0) == 0;
    if (!any) throw ConfigError("--only", "\"" + p + "\" matches no run of the campaign (its first run is " + runs.front().name + ")");
  }
  for (const CampaignRun& r : runs)
    for (const std::string& p : patterns)
      if (fnmatch(p.c_str(), r.name.c_str(), 0) == 0) {
        out.push_back(r);
        break;
      }
  return out;
}

int prepare_shared(const std::vector<CampaignRun>& runs, size_t leader, const std::string& dir) {
  const CampaignRun& r = runs.at(leader);
  const std::string key = preparation_key(r);
  if (key.empty()) throw std::logic_error("prepare_shared: " + r.name + " has no shear stage last");
  const fs::path root = fs::path(dir) / ".prepared";
  open_collection_folder(root, "prepared specimens");
  const PreparedSpecimen p{(root / key).string(), key};
  if (fs::exists(fs::path(p.dir) / kPreparedFile)) return 0;
  return prepare_logged(r, p, 0, {});
}

int run_campaign(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                 const CampaignOptions& opt) {
  if (opt.task >= static_cast<long>(runs.size()))
    throw ConfigError("--task", std::to_string(opt.task) + " is beyond the campaign's " + std::to_string(runs.size()) +
                                    " run(s) (0 to " + std::to_string(runs.size() - 1) + ")");
  const bool task_mode = opt.task >= 0;
  open_collection_folder(dir, "campaign");
  const FolderLock lock(dir, task_mode ? FolderLock::Mode::shared : FolderLock::Mode::exclusive);
  std::vector<const CampaignRun*> chosen;
  for (const CampaignRun& r : runs) chosen.push_back(&r);
  std::optional<FolderLock> run_lock;
  if (task_mode) {
    chosen = {&runs[static_cast<size_t>(opt.task)]};
    run_lock.emplace(dir, FolderLock::Mode::exclusive, ".granlab.lock." + chosen.front()->name);
  }
  {
    // every task of an array writes the same campaign.json: each through a file of its own
    // (host and pid: the tasks may run on several machines)
    char host[256] = {};
    if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
    const fs::path tmp = fs::path(dir) / ("campaign.json.tmp." + safe_label(host) + "." + std::to_string(getpid()));
    std::ofstream(tmp) << campaign.dump(2) << '\n';
    fs::rename(tmp, fs::path(dir) / "campaign.json");
  }
  const std::vector<const CampaignRun*> todo = runs_to_do(chosen, dir, opt, true);
  const int cores = opt.threads > 0 ? opt.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int jobs = std::max(1, std::min<int>(opt.jobs > 0 ? opt.jobs : cores, static_cast<int>(todo.size())));
  const bool single = jobs == 1;
  const bool in_process = single && !opt.always_fork;

  // Runs in processes share the cores: the number of runs in progress lives in shared
  // memory, and each run sets its OpenMP threads to cores / runs in progress at every
  // tick of the laboratory (RunCallbacks::tick, about twice a second), so the last run
  // takes the cores the others leave. Results do not depend on the thread count.
  void* shared = mmap(nullptr, sizeof(std::atomic<int>), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shared == MAP_FAILED) throw std::runtime_error("cannot share the run count between processes");
  auto* active = new (shared) std::atomic<int>(0);
  auto share_cores = [&] { omp_set_num_threads(std::max(1, cores / std::max(1, active->load()))); };

  // Runs that differ only in their shear stage share one preparation: it runs once into
  // DIR/.prepared/KEY (the state at the shear stage's start, with its records), and each
  // of them starts from there, bit for bit as if it had prepared its own specimen.
  // A task (an array task, an MPI rank's run) prepares none for others, but starts from
  // one that is there: the ranks' dispatcher has them made first (shared_preparations).
  std::map<const CampaignRun*, PreparedSpecimen> prepared;
  std::vector<std::function<int()>> preparations;
  const fs::path prepared_root = fs::path(dir) / ".prepared";
  for (const auto& [key, members] : preparation_groups(todo, opt)) {
    const PreparedSpecimen p{(prepared_root / key).string(), key};
    const bool there = fs::exists(fs::path(p.dir) / kPreparedFile);
    // one run alone prepares its own, unless an earlier campaign here left its specimen
    // or later ones are to start from it
    if (((members.size() < 2 && !opt.keep_preparations) || task_mode) && !there) continue;
    for (const CampaignRun* r : members) prepared[r] = p;
    if (there) continue;
    const CampaignRun* first = members.front();
    preparations.push_back([&, first, p, n = members.size()]() -> int {
      omp_set_num_threads(std::max(1, cores / jobs));
      return prepare_logged(*first, p, n, single ? std::function<void()>() : share_cores);
    });
  }
  if (!preparations.empty()) {
    open_collection_folder(prepared_root, "prepared specimens");
    if (opt.log_runs) std::fprintf(stderr, "granlab: %zu preparation(s) shared by their runs first\n", preparations.size());
  }

  auto run_one = [&](const CampaignRun& r, int threads) -> int {
    omp_set_num_threads(threads);
    auto progress = [&](const Progress& p) {
      char eta[32] = "?";
      if (p.seconds_left >= 0) std::snprintf(eta, sizeof eta, "%.0f s", p.seconds_left);
      std::fprintf(stderr, single ? "\r%s | %s | eps_a %.4f | s1/s3 %.3f | %.0f steps/s | left %s   " : "%s | %s | eps_a %.4f | s1/s3 %.3f | %.0f steps/s | left %s\n",
                   r.name.c_str(), p.stage.c_str(), p.eps_a, p.sigma_ratio, p.steps_per_s, eta);
    };
    try {
      const auto from = prepared.find(&r);
      const RunSummary s = run_to_folder(r.def, r.config, (fs::path(dir) / r.name).string(),
                                         opt.progress ? progress : std::function<void(const Progress&)>(),
                                         single ? std::function<void()>() : share_cores,
                                         from == prepared.end() ? nullptr : &from->second);
      if (opt.progress && single) std::fputc('\n', stderr);
      if (opt.log_runs) std::fprintf(stderr, "granlab: %s done: e0 %.3f, phi_max %.2f deg at eps_a %.3f, psi_max %.2f deg, I %.2g, kappa %.3g, %ld steps in %.1f s\n",
                   r.name.c_str(), s.e0, s.phi_max_deg, s.eps_a_at_peak, s.psi_max_deg, s.inertial_number, s.kappa, s.steps, s.wall_seconds);
      if (opt.timers) {
        const World::Timers& t = s.phases;
        const double other = s.wall_seconds - t.neighbours - t.forces - t.bodies;
        const double all = std::max(s.wall_seconds, 1e-9);
        std::fprintf(stderr, "granlab: %s time: neighbours %.1f s (%.0f %%), forces %.1f s (%.0f %%), gather + integration %.1f s (%.0f %%), servo, records and frames %.1f s (%.0f %%)\n",
                     r.name.c_str(), t.neighbours, 100 * t.neighbours / all, t.forces, 100 * t.forces / all, t.bodies,
                     100 * t.bodies / all, other, 100 * other / all);
      }
      return 0;
    } catch (const InstabilityError& e) {
      std::fprintf(stderr, "\ngranlab: %s went unstable: %s\n", r.name.c_str(), e.what());
      return 3;
    } catch (const RunInterrupted& e) {
      std::fprintf(stderr, "\ngranlab: %s %s: run the campaign again to continue it\n", r.name.c_str(), e.what());
      return kInterruptedStatus;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "\ngranlab: %s failed: %s\n", r.name.c_str(), e.what());
      return 1;
    }
  };

  int status = run_pool(preparations, std::min<int>(jobs, std::max<int>(1, preparations.size())), in_process, active);
  if (status < kInterruptedStatus) {
    std::vector<std::function<int()>> tasks;
    for (const CampaignRun* r : todo) tasks.push_back([&, r] { return run_one(*r, single ? cores : std::max(1, cores / jobs)); });
    status = std::max(status, run_pool(tasks, jobs, in_process, active));
  }
  munmap(shared, sizeof(std::atomic<int>));
  return status;
}

}  // namespace granlab
