// app/mpi_runner.cpp -- see mpi_runner.hpp.
#include "mpi_runner.hpp"

#include "output_folder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <thread>

#ifdef GRANLAB_HAVE_MPI
// the C interface only: Open MPI's and MPICH's headers would pull in the removed C++ bindings
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace granlab {

namespace fs = std::filesystem;

#ifdef GRANLAB_HAVE_MPI

namespace {

bool g_mpi = false;
constexpr int kTagAsk = 1, kTagRun = 2;
// how often a waiting rank looks: Open MPI's blocking calls spin, taking a core from the
// ranks that run (measured on rank 0: 1.19-1.24x the one-machine pool's time, 1.05x polling)
constexpr std::chrono::milliseconds kPoll{20};

int env_int(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : 0;
}

}  // namespace

bool started_under_mpi(int& argc, char**& argv) {
  // a launcher's rank count: Open MPI's mpirun, then PMI/PMIx (srun, MPICH's hydra)
  int size = env_int("OMPI_COMM_WORLD_SIZE");
  if (size == 0) size = env_int("PMI_SIZE");
  if (size == 0) size = env_int("PMIX_SIZE");
  if (size < 2) return false;
  MPI_Init(&argc, &argv);
  g_mpi = true;
  return true;
}

int mpi_rank() {
  if (!g_mpi) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

void finish_mpi() {
  if (g_mpi) MPI_Finalize();
  g_mpi = false;
}

void abort_mpi(int status) {
  if (g_mpi) MPI_Abort(MPI_COMM_WORLD, status);
}

namespace {

// Rank 0's view of the workers between batches: the ranks waiting for an order (their
// request answered by none yet).
std::vector<int> g_waiting;

// Rank 0: the orders (JSON text) handed out one at a time to whichever worker asks
// first; returns when every order is done, with the worst status they reported. A
// worker that reports an interrupted run gets no more, nor does anyone after it.
int hand_out(const std::vector<std::string>& orders) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::vector<char> busy(static_cast<size_t>(size), 0);
  int status = 0, busy_count = 0;
  size_t next = 0;
  auto give = [&](int worker) {
    const std::string& o = orders[next++];
    MPI_Send(o.data(), static_cast<int>(o.size()), MPI_CHAR, worker, kTagRun, MPI_COMM_WORLD);
    busy[static_cast<size_t>(worker)] = 1;
    ++busy_count;
  };
  std::sort(g_waiting.begin(), g_waiting.end());  // the lowest rank first: the same order on every call
  std::vector<int> waiting;
  for (int w : g_waiting)
    if (next < orders.size()) give(w);
    else waiting.push_back(w);
  g_waiting = waiting;
  while (busy_count > 0 || (next < orders.size() && static_cast<int>(g_waiting.size()) < size - 1)) {
    int last = 0, arrived = 0;
    MPI_Status st;
    MPI_Request req;
    MPI_Irecv(&last, 1, MPI_INT, MPI_ANY_SOURCE, kTagAsk, MPI_COMM_WORLD, &req);
    while (MPI_Test(&req, &arrived, &st), !arrived) std::this_thread::sleep_for(kPoll);
    const int w = st.MPI_SOURCE;
    if (busy[static_cast<size_t>(w)]) {
      busy[static_cast<size_t>(w)] = 0;
      --busy_count;
      status = std::max(status, last);
      if (last >= kInterruptedStatus) next = orders.size();
    }
    if (next < orders.size()) give(w);
    else g_waiting.push_back(w);
  }
  return status;
}

// An order to a worker: prepare a shared specimen or run a run, with the options of the
// runner that dispatches it.
std::string order(const char* what, const std::string& dir, const Json& campaign, const CampaignRun& r,
                  const CampaignOptions& opt) {
  return Json{{"do", what},         {"dir", dir},           {"campaign", campaign},     {"name", r.name},
              {"config", r.config}, {"force", opt.force},   {"log_runs", opt.log_runs}, {"timers", opt.timers}}
      .dump();
}

// The relative cost of a run's shearing, for the queue's order: its sub-spheres times
// its steps up to a factor common to runs of one grading, eps_max / I sqrt(kappa) with
// kappa = Kn / (sigma3 d50) (Hertz-Mindlin: (E / sigma3)^(2/3)); 0 (unknown, queued
// last in campaign order) for a run sheared at a set strain rate or without a shear.
double estimated_cost(const RunDef& d) {
  if (d.stages.empty() || !std::holds_alternative<ShearDef>(d.stages.back())) return 0;
  const ShearDef& sh = std::get<ShearDef>(d.stages.back());
  double sigma3 = sh.sigma3.value_or(0);
  for (const StageDef& st : d.stages)
    if (const auto* c = std::get_if<ConsolidationDef>(&st); c && !sh.sigma3) sigma3 = c->stress;
  if (sh.rate.strain_rate > 0 || !(sh.rate.inertial_number > 0) || !(sigma3 > 0)) return 0;
  double spheres = 0;
  for (const auto& [name, t] : d.specimen.templates) spheres += static_cast<double>(t.spheres.size());
  spheres = d.specimen.templates.empty() ? 1 : spheres / static_cast<double>(d.specimen.templates.size());
  const double stiffness = d.material.model == ContactModel::linear ? std::sqrt(d.material.kn / sigma3)
                                                                     : std::cbrt(d.material.young / sigma3);
  return d.specimen.particles * spheres * sh.axial_strain / sh.rate.inertial_number * stiffness;
}

}  // namespace

int mpi_dispatch(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                 const CampaignOptions& opt) {
  // the folder first, before any rank writes into it
  open_collection_folder(dir, "campaign");
  std::vector<std::string> orders;
  const std::vector<size_t> leaders = shared_preparations(runs, dir, opt);
  if (!leaders.empty()) {
    open_collection_folder(fs::path(dir) / ".prepared", "prepared specimens");
    for (size_t k : leaders) orders.push_back(order("prepare", dir, campaign, runs[k], opt));
    if (opt.log_runs) std::fprintf(stderr, "granlab: %zu preparation(s) shared by their runs first\n", leaders.size());
  }
  int status = hand_out(orders);
  if (status >= kInterruptedStatus) return status;
  // the runs, the costliest first (a long run started last would keep one rank busy while
  // the rest wait)
  std::vector<size_t> queue(runs.size());
  std::vector<double> cost(runs.size());
  for (size_t k = 0; k < runs.size(); ++k) queue[k] = k, cost[k] = estimated_cost(runs[k].def);
  std::stable_sort(queue.begin(), queue.end(), [&](size_t a, size_t b) { return cost[a] > cost[b]; });
  orders.clear();
  for (size_t k : queue) orders.push_back(order("run", dir, campaign, runs[k], opt));
  return std::max(status, hand_out(orders));
}

int mpi_serve(const CampaignOptions& opt) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  CampaignOptions o = opt;
  if (o.threads <= 0) {
    // the node's cores over the ranks on it (rank 0, which only hands out runs, counted
    // too where it shares the node: one core too few rather than one too many)
    const int omp = env_int("OMP_NUM_THREADS");
    const int local = std::max(1, env_int("OMPI_COMM_WORLD_LOCAL_SIZE"));
    o.threads = omp > 0 ? omp : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / local);
  }
  o.jobs = 1;
  o.progress = false;
  o.task = 0;
  int last = 0, status = 0;
  while (true) {
    MPI_Send(&last, 1, MPI_INT, 0, kTagAsk, MPI_COMM_WORLD);
    // the order, waited for by polling (kPoll)
    int arrived = 0, length = 0;
    MPI_Status st;
    while (MPI_Iprobe(0, kTagRun, MPI_COMM_WORLD, &arrived, &st), !arrived) std::this_thread::sleep_for(kPoll);
    MPI_Get_count(&st, MPI_CHAR, &length);
    std::string text(static_cast<size_t>(length), '\0');
    MPI_Recv(text.data(), length, MPI_CHAR, 0, kTagRun, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (text.empty()) break;  // no more work
    const Json what = Json::parse(text);
    const std::string dir = what["dir"];
    std::vector<CampaignRun> one(1);
    one[0].name = what["name"];
    one[0].config = what["config"];
    o.force = what["force"];
    o.log_runs = what["log_runs"];
    o.timers = what["timers"];
    try {
      one[0].def = read_run(one[0].config);
      last = what["do"] == "prepare" ? prepare_shared(one, 0, dir) : run_campaign(one, what["campaign"], dir, o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "granlab: rank %d, %s %s: %s\n", rank, what["do"].get<std::string>().c_str(),
                   one[0].name.c_str(), e.what());
      last = 1;
    }
    status = std::max(status, last);
  }
  return mpi_all_status(status);
}

int mpi_release_workers(int status) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  // every worker asks once more after its last order; an empty order stops it
  while (static_cast<int>(g_waiting.size()) < size - 1) {
    int last = 0;
    MPI_Status st;
    MPI_Request req;
    int arrived = 0;
    MPI_Irecv(&last, 1, MPI_INT, MPI_ANY_SOURCE, kTagAsk, MPI_COMM_WORLD, &req);
    while (MPI_Test(&req, &arrived, &st), !arrived) std::this_thread::sleep_for(kPoll);
    g_waiting.push_back(st.MPI_SOURCE);
  }
  for (int w : g_waiting) MPI_Send(nullptr, 0, MPI_CHAR, w, kTagRun, MPI_COMM_WORLD);
  g_waiting.clear();
  return mpi_all_status(status);
}

int mpi_all_status(int status) {
  // the job's status on every rank; a rank done early waits here by polling too, so as
  // not to spin on a core a rank still running could use
  MPI_Request req;
  int done = 0;
  MPI_Iallreduce(MPI_IN_PLACE, &status, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &req);
  while (MPI_Test(&req, &done, MPI_STATUS_IGNORE), !done) std::this_thread::sleep_for(kPoll);
  return status;
}

int run_campaign_over_mpi(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                          const CampaignOptions& opt) {
  if (mpi_rank() != 0) throw std::logic_error("run_campaign_over_mpi is rank 0's: the other ranks call mpi_serve");
  open_collection_folder(dir, "campaign");
  int status = 0;
  {
    // held shared to the end, so that a one-machine runner never starts on it meanwhile
    const FolderLock lock(dir, FolderLock::Mode::shared);
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    std::fprintf(stderr, "granlab run: %zu run(s) over %d MPI rank(s)\n", runs.size(), size - 1);
    status = mpi_release_workers(mpi_dispatch(runs, campaign, dir, opt));
  }
  finish_mpi();
  return status;
}

#else

bool started_under_mpi(int&, char**&) { return false; }
int mpi_rank() { return 0; }
void finish_mpi() {}
void abort_mpi(int) {}
int run_campaign_over_mpi(const std::vector<CampaignRun>&, const Json&, const std::string&, const CampaignOptions&) {
  throw std::logic_error("granlab was built without MPI");
}
int mpi_dispatch(const std::vector<CampaignRun>&, const Json&, const std::string&, const CampaignOptions&) {
  throw std::logic_error("granlab was built without MPI");
}
int mpi_serve(const CampaignOptions&) { throw std::logic_error("granlab was built without MPI"); }
int mpi_release_workers(int status) { return status; }
int mpi_all_status(int status) { return status; }

#endif

}  // namespace granlab
