// app/mpi_runner.cpp -- see mpi_runner.hpp.
#include "mpi_runner.hpp"

#include "output_folder.hpp"

#include <chrono>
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

int run_campaign_over_mpi(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                          const CampaignOptions& opt) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int status = 0;
  if (rank == 0) {
    // the folder first, before any rank writes into it; held shared to the end, so that a
    // one-machine runner never starts on it meanwhile
    open_collection_folder(dir, "campaign");
    const FolderLock lock(dir, FolderLock::Mode::shared);
    std::fprintf(stderr, "granlab run: %zu run(s) over %d MPI rank(s)\n", runs.size(), size - 1);
    long next = 0;
    int stopped = 0;
    while (stopped < size - 1) {
      // waiting by polling (kPoll)
      int last = 0, arrived = 0;
      MPI_Status st;
      MPI_Request req;
      MPI_Irecv(&last, 1, MPI_INT, MPI_ANY_SOURCE, kTagAsk, MPI_COMM_WORLD, &req);
      while (MPI_Test(&req, &arrived, &st), !arrived) std::this_thread::sleep_for(kPoll);
      if (last > status) status = last;
      // a run that failed does not stop the others; an interrupted rank gets no more
      long give = next < static_cast<long>(runs.size()) && last < kInterruptedStatus ? next++ : -1;
      if (give < 0) ++stopped;
      MPI_Send(&give, 1, MPI_LONG, st.MPI_SOURCE, kTagRun, MPI_COMM_WORLD);
    }
  } else {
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
    int last = 0;
    while (true) {
      long task = -1;
      MPI_Send(&last, 1, MPI_INT, 0, kTagAsk, MPI_COMM_WORLD);
      MPI_Recv(&task, 1, MPI_LONG, 0, kTagRun, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (task < 0) break;
      o.task = task;
      try {
        last = run_campaign(runs, campaign, dir, o);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "granlab: rank %d, run %s: %s\n", rank, runs[static_cast<size_t>(task)].name.c_str(), e.what());
        last = 1;
      }
      if (last > status) status = last;
    }
  }
  // the campaign's status on every rank; a rank done early waits here by polling too, so
  // as not to spin on a core a rank still running could use
  MPI_Request req;
  int done = 0;
  MPI_Iallreduce(MPI_IN_PLACE, &status, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD, &req);
  while (MPI_Test(&req, &done, MPI_STATUS_IGNORE), !done) std::this_thread::sleep_for(kPoll);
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

#endif

}  // namespace granlab
