// tests/cli.hpp -- running the granlab command from a test, without a shell: an argument
// vector, a working folder, stderr captured to a file.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace granlab::test {

struct CliResult {
  int status = -1;  // exit status; 128 + signal when killed
  std::string err;  // what it wrote to stderr
  std::string out;  // what it wrote to stdout (granlab_cli only)
};

// Starts ARGV[0] (a path, or a name found on PATH) in `cwd` with stderr into `err_file`
// and stdout into `out_file` (the same file: both into it; empty: discarded); returns its pid.
inline pid_t start_program(std::vector<std::string> argv_s, const std::filesystem::path& cwd,
                           const std::filesystem::path& err_file, const std::filesystem::path& out_file = {}) {
  const std::string where = cwd.string(), err = err_file.string();
  const bool same = out_file == err_file;
  const std::string out = out_file.empty() ? std::string("/dev/null") : out_file.string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) dup2(fd, STDERR_FILENO);
    const int ofd = same ? fd : open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (ofd >= 0) dup2(ofd, STDOUT_FILENO);
    if (chdir(where.c_str()) != 0) _exit(126);
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Starts `granlab ARGS...` in `cwd` with stderr into `err_file` (and stdout into
// `out_file`, or discarded); returns its pid.
inline pid_t start_granlab(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                           const std::filesystem::path& err_file, const std::filesystem::path& out_file = {}) {
  std::vector<std::string> argv = {GRANLAB_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return start_program(argv, cwd, err_file, out_file);
}

inline std::string read_text(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline CliResult wait_granlab(pid_t pid, const std::filesystem::path& err_file) {
  int raw = 0;
  waitpid(pid, &raw, 0);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw), read_text(err_file), {}};
}

// Runs `granlab ARGS...` in `cwd` to its end.
inline CliResult granlab_cli(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
  const std::filesystem::path err = cwd / ".granlab_test_stderr.txt", out = cwd / ".granlab_test_stdout.txt";
  const pid_t pid = start_granlab(args, cwd, err, out);
  CliResult r = wait_granlab(pid, err);
  r.out = read_text(out);
  std::filesystem::remove(err);
  std::filesystem::remove(out);
  return r;
}

}  // namespace granlab::test
