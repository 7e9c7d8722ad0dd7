// app/slurm.cpp -- see slurm.hpp.
#include "slurm.hpp"

#include "output_folder.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <stdexcept>

namespace granlab {

namespace fs = std::filesystem;

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

fs::path this_executable() { return fs::read_symlink("/proc/self/exe"); }

SlurmArray write_slurm_array(const fs::path& campaign_file, const fs::path& dir, size_t runs, int cpus_per_task,
                             const std::string& job_name, const fs::path& granlab) {
  if (runs == 0) throw std::invalid_argument("a campaign without runs");
  open_collection_folder(dir, "campaign");
  const fs::path slurm = dir / "slurm";
  open_collection_folder(slurm, "slurm job array");
  const fs::path campaign = fs::absolute(campaign_file).lexically_normal();
  const fs::path out = fs::absolute(dir).lexically_normal();
  SlurmArray a;
  a.script = slurm / "array.sh";
  const fs::path tmp = slurm / "array.sh.tmp";
  {
    std::ofstream f(tmp);
    // the #SBATCH lines carry no path: the log and job name go on the sbatch command
    // line, an argument vector
    f << "#!/bin/bash\n"
      << "# granlab: one array task per run of " << campaign.filename().string() << " (" << runs << " runs);\n"
      << "# task K runs the K-th run in the campaign's order into its own folder of the campaign\n"
      << "# folder. Resubmitting is safe: complete runs are skipped, killed ones continue from\n"
      << "# their checkpoints. Submit with: sbatch --array=0-" << runs - 1 << " ... (granlab run --slurm prints it)\n"
      << "#SBATCH --array=0-" << runs - 1 << "\n"
      << "#SBATCH --cpus-per-task=" << cpus_per_task << "\n"
      << "#SBATCH --ntasks=1\n"
      << "set -euo pipefail\n"
      << ": \"${SLURM_ARRAY_TASK_ID:?not inside a Slurm array task}\"\n"
      << "export OMP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-" << cpus_per_task << "}\"\n"
      << "exec " << shell_quoted(granlab.string()) << " run " << shell_quoted(campaign.string()) << " -o "
      << shell_quoted(out.string()) << " --task \"$SLURM_ARRAY_TASK_ID\" -t \"$OMP_NUM_THREADS\" -q\n";
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::permissions(tmp, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  fs::rename(tmp, a.script);
  a.sbatch = {"sbatch",
              "--job-name=" + job_name,
              "--array=0-" + std::to_string(runs - 1),
              "--cpus-per-task=" + std::to_string(cpus_per_task),
              "--output=" + (out / "slurm" / "task_%a.log").string(),
              a.script.string()};
  return a;
}

int submit_slurm_array(const SlurmArray& a) {
  std::vector<char*> argv;
  for (const std::string& s : a.sbatch) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start sbatch");
  if (pid == 0) {
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace granlab
