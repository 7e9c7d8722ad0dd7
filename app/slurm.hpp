// app/slurm.hpp -- a campaign as a Slurm job array.
//
//   granlab run CAMPAIGN.json -o DIR --slurm [--cpus-per-task N] [--submit]
// writes DIR/slurm/array.sh, one array task per run of the campaign (task K runs the
// K-th run in the campaign's order: `granlab run CAMPAIGN.json -o DIR --task K`), and
// prints the sbatch command that submits it, or runs that command with --submit. Every
// task writes only its own run's folder (complete or absent, as on one machine), so a
// resubmission redoes only what is missing: a complete run is skipped, a killed one
// continues from its checkpoint. The paths in the script are single-quoted for bash
// (shell_quoted), so no name from a config or a folder is ever interpreted by a shell.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace granlab {

struct SlurmArray {
  std::filesystem::path script;     // DIR/slurm/array.sh
  std::vector<std::string> sbatch;  // the command that submits it, as an argument vector
};

// Writes the array script for `runs` runs of `campaign_file` into DIR (a folder of
// granlab's, made if absent) and returns it with its sbatch command. `granlab` is the
// executable the tasks start (its absolute path).
SlurmArray write_slurm_array(const std::filesystem::path& campaign_file, const std::filesystem::path& dir, size_t runs,
                             int cpus_per_task, const std::string& job_name, const std::filesystem::path& granlab);

// Runs the sbatch command directly (no shell); its exit status, 127 when sbatch is absent.
int submit_slurm_array(const SlurmArray& a);

// `s` as one bash word: single-quoted, a quote written '\''.
std::string shell_quoted(const std::string& s);

// The path of the running executable (/proc/self/exe), for the tasks to start.
std::filesystem::path this_executable();

}  // namespace granlab
