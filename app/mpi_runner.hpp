// app/mpi_runner.hpp -- a campaign over MPI ranks, without a scheduler of our own.
//
//   mpirun -n N granlab run CAMPAIGN.json -o DIR [-t THREADS_PER_RANK]
//   mpirun -n N granlab calibrate CALIBRATION.json -o DIR [-t THREADS_PER_RANK]
// Rank 0 hands out the campaign's runs one at a time (a dynamic queue: the next run goes
// to the first rank that finishes one, the costliest first, after the specimens runs
// share), or a calibration's batches of evaluations, its loop running on rank 0 alone;
// ranks 1..N-1 each run what they are handed (as JSON text: the run's name and config), with
// OpenMP threads inside the rank (-t, else OMP_NUM_THREADS, else the node's cores over
// the ranks on it). Each run is written exactly as `granlab run --task K` writes it (app/slurm.hpp:
// the campaign folder under a shared lock, the run under its own, the run's folder complete
// or absent), so the folder holds the bytes of one machine's runner, and a campaign whose
// rank died is finished by running it again. Built only when CMake finds MPI
// (GRANLAB_HAVE_MPI); a build without it runs every campaign on one machine.
#pragma once

#include "campaign.hpp"

namespace granlab {

// True when this process was started by mpirun / srun with more than one rank (it then
// initialises MPI); false in a build without MPI or outside a launcher.
bool started_under_mpi(int& argc, char**& argv);

// The rank (0 when not under MPI).
int mpi_rank();

// Rank 0's part of a campaign over the ranks, the others being in mpi_serve: hands out
// the runs and returns the campaign's status (0 when every run completed), which
// mpi_serve returns on every other rank. Call only when started_under_mpi; finalises
// MPI.
int run_campaign_over_mpi(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                          const CampaignOptions& opt);

// The pieces of that, for a job whose batches of runs come one after another (a
// calibration): rank 0 calls mpi_dispatch for each batch (it returns when the batch is
// done, with its status, like run_campaign: the shared preparations first, then the
// runs, the costliest first by their sub-spheres times shearing steps), then
// mpi_release_workers; every other rank calls mpi_serve, which runs what it is handed
// until released. Both return the job's worst status, the same on every rank.
int mpi_dispatch(const std::vector<CampaignRun>& runs, const Json& campaign, const std::string& dir,
                 const CampaignOptions& opt);
int mpi_release_workers(int status);
int mpi_serve(const CampaignOptions& opt);
// The worst of every rank's status, on every rank.
int mpi_all_status(int status);

// Finalises MPI when it was initialised.
void finish_mpi();

// Ends every rank with `status` when MPI is initialised (an error on one rank, which the
// others would otherwise wait on for ever); returns otherwise.
void abort_mpi(int status);

}  // namespace granlab
