// The rule that keeps a user's files safe (app/output_folder.hpp): granlab replaces
// or deletes only a folder it wrote itself, no name from the data reaches a shell, one
// runner at a time writes a campaign folder, its runs die with it, and a damaged run is
// redone. Each case failed before the fix that it guards.
#include "cli.hpp"
#include "lab_fixtures.hpp"
#include "app/output_folder.hpp"

#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

using namespace granlab;
using namespace granlab::test;
namespace fs = std::filesystem;

namespace {

const char* kScene = R"({
  "materials": {"grain": {"model": "linear", "kn": 1e5, "ks": 5e4, "friction": 0.3, "damping_ratio": 0.1}},
  "templates": {"ball": {"spheres": [[0, 0, 0, 0.001]]}},
  "bodies": [{"template": "ball", "material": "grain", "position": [0, 0, 0], "velocity": [0.1, 0, 0]},
             {"template": "ball", "material": "grain", "position": [0.0021, 0, 0]}],
  "time_step": {"fraction": 0.2},
  "steps": 100,
  "output_every": 50
})";

// A folder with a scene and a file of the user's beside it.
fs::path user_folder(const std::string& name) {
  const fs::path d = scratch("output_safety", name);
  std::ofstream(d / "scene.json") << kScene;
  std::ofstream(d / "notes.txt") << "the user's own file\n";
  return d;
}

bool user_files_intact(const fs::path& d) {
  return fs::exists(d / "scene.json") && read_text(d / "notes.txt") == "the user's own file\n";
}

// A campaign of two short runs of the small specimen (sweeping the friction).
Json two_run_campaign() {
  Json c = small_run(R"({"type": "shear", "path": "triaxial_compression", "inertial_number": 5e-3, "axial_strain": 0.03})");
  c["sweep"] = {{"/material/friction", {0.4, 0.5}}};
  return c;
}

}  // namespace

TEST_CASE("the output option refuses the current folder, a folder above it, the input and a user's folder", "[safety]") {
  const fs::path d = user_folder("refuse");
  fs::create_directories(d / "sub");
  fs::create_directories(d / "theirs");
  std::ofstream(d / "theirs" / "data.csv") << "1,2,3\n";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"simulate", "scene.json", "-o", "."}, {"simulate", "scene.json", "-o", "./"},
        {"simulate", "scene.json", "-o", ".."}, {"simulate", "scene.json", "-o", "scene.json"},
        {"simulate", "scene.json", "-o", ""}, {"simulate", "scene.json", "-o", "theirs"},
        {"simulate", "scene.json", "-o", "theirs/"}, {"simulate", "scene.json", "-o", "/"},
        {"band", "scene.json", "-o", "."}, {"run", "scene.json", "-o", "."}, {"run", "scene.json", "-o", "theirs"}}) {
    CAPTURE(args[0], args[3]);
    const CliResult r = granlab_cli(args, d);
    CHECK(r.status == 2);
    CHECK(r.err.find("-o") != std::string::npos);
    CHECK(user_files_intact(d));
    CHECK(read_text(d / "theirs" / "data.csv") == "1,2,3\n");
  }
  // from a sub-folder, its parent (which holds the input) is refused too
  CHECK(granlab_cli({"simulate", "../scene.json", "-o", ".."}, d / "sub").status == 2);
  CHECK(user_files_intact(d));
}

TEST_CASE("an output named with a trailing slash replaces granlab's own earlier output, and only that", "[safety]") {
  const fs::path d = user_folder("trailing");
  REQUIRE(granlab_cli({"simulate", "scene.json", "-o", "prev/"}, d).status == 0);
  REQUIRE(written_by_granlab(d / "prev"));
  std::ofstream(d / "prev" / "stale.txt") << "from the first run\n";
  REQUIRE(granlab_cli({"simulate", "scene.json", "-o", "prev/"}, d).status == 0);
  CHECK(fs::exists(d / "prev" / "energy.csv"));
  CHECK_FALSE(fs::exists(d / "prev" / "stale.txt"));  // replaced whole
  CHECK_FALSE(fs::exists(d / "prev" / ".partial"));
  CHECK_FALSE(fs::exists(d / "prev.partial"));
  CHECK(user_files_intact(d));
  // an empty folder of the user's is accepted
  fs::create_directories(d / "empty");
  CHECK(granlab_cli({"simulate", "scene.json", "-o", "empty"}, d).status == 0);
  CHECK(fs::exists(d / "empty" / "energy.csv"));
}

TEST_CASE("a stale DIR.partial that granlab did not write is left alone", "[safety]") {
  const fs::path d = user_folder("partial");
  fs::create_directories(d / "out.partial");
  std::ofstream(d / "out.partial" / "keep.txt") << "mine\n";
  const CliResult r = granlab_cli({"simulate", "scene.json", "-o", "out"}, d);
  CHECK(r.status != 0);
  CHECK(r.err.find("not written by granlab") != std::string::npos);
  CHECK(read_text(d / "out.partial" / "keep.txt") == "mine\n");
}

TEST_CASE("a template name from the data never reaches a shell or a gnuplot command", "[safety]") {
  const fs::path d = scratch("output_safety", "injection");
  Json c = small_run(R"({"type": "shear", "path": "triaxial_compression", "inertial_number": 5e-3, "axial_strain": 0.005})");
  const std::string evil = "t';touch PWNED;'`touch PWNED2`";
  c["specimen"]["templates"][evil] = c["specimen"]["templates"]["ball"];
  c["specimen"]["mix"] = {{{"template", "ball"}, {"fraction", 1}}};
  c["sweep"] = {{"/specimen/templates/" + evil, {c["specimen"]["templates"]["ball"]}}};
  std::ofstream(d / "c.json") << c.dump(2);
  const CliResult run = granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d);
  REQUIRE(run.status == 0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d / "camp"))
    if (e.is_directory()) names.push_back(e.path().filename().string());
  REQUIRE(names.size() == 1);
  for (char ch : names[0]) CHECK((std::isalnum(static_cast<unsigned char>(ch)) || std::string("._-=").find(ch) != std::string::npos));
  const CliResult rep = granlab_cli({"report", "camp"}, d);
  CHECK(rep.status == 0);
  // a folder name with quotes, made by hand, reaches gnuplot and the page quoted
  fs::copy(d / "camp" / names[0], d / "camp" / "it's `touch PWNED3`", fs::copy_options::recursive);
  CHECK(granlab_cli({"report", "camp"}, d).status == 0);
  for (const auto& e : fs::recursive_directory_iterator(d)) CHECK(e.path().filename().string().rfind("PWNED", 0) != 0);
  CHECK(read_text(d / "camp" / "report.html").find("it&#39;s") != std::string::npos);
}

TEST_CASE("two runners never share a campaign folder, and runs die with their runner", "[safety]") {
  const fs::path d = scratch("output_safety", "lock");
  std::ofstream(d / "c.json") << two_run_campaign().dump(2);
  const pid_t first = start_granlab({"run", "c.json", "-o", "camp", "-q", "-j", "2"}, d, d / "first.txt");
  // wait until it holds the lock and its runs have begun
  for (int k = 0; k < 200 && !fs::exists(d / "camp" / "friction=0.4.partial"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const CliResult second = granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d);
  CHECK(second.status != 0);
  CHECK(second.err.find("in use by another granlab") != std::string::npos);
  // killed hard, the runner takes its runs with it: the lock is free again at once (the
  // runs hold it too, through the inherited descriptor)
  kill(first, SIGKILL);
  CHECK(wait_granlab(first, d / "first.txt").status == 128 + SIGKILL);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const CliResult rerun = granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d);
  CHECK(rerun.status == 0);
  CHECK(rerun.err.find("in use") == std::string::npos);
  for (const char* n : {"friction=0.4", "friction=0.5"}) {
    CHECK(check_manifest(d / "camp" / n).empty());
    CHECK_FALSE(fs::exists(d / "camp" / (std::string(n) + ".partial")));
  }
}

TEST_CASE("a run whose files no longer match its manifest is redone, saying so", "[safety]") {
  const fs::path d = scratch("output_safety", "manifest");
  Json c = two_run_campaign();
  c.erase("sweep");
  std::ofstream(d / "c.json") << c.dump(2);
  REQUIRE(granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d).status == 0);
  const fs::path run = d / "camp" / "run";
  REQUIRE(check_manifest(run).empty());
  const std::string macro = read_text(run / "macro.csv");
  // unchanged: skipped
  CHECK(granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d).err.find("complete, skipped") != std::string::npos);
  // results.h5 deleted, macro.csv emptied, summary.json garbage: redone
  fs::remove(run / "results.h5");
  std::ofstream(run / "macro.csv").close();
  std::ofstream(run / "summary.json") << "garbage";
  CHECK_FALSE(check_manifest(run).empty());
  const CliResult redo = granlab_cli({"run", "c.json", "-o", "camp", "-q"}, d);
  CHECK(redo.status == 0);
  CHECK(redo.err.find("run again") != std::string::npos);
  CHECK(check_manifest(run).empty());
  CHECK(read_text(run / "macro.csv") == macro);  // the same run, the same bytes
  // a band analysis added later does not make the run incomplete
  REQUIRE(granlab_cli({"band", "camp/run", "-o", "camp/run/band", "--no-plots"}, d).status == 0);
  CHECK(check_manifest(run).empty());
}

TEST_CASE("a campaign folder appears with its whole marker, so runners that start beside it (MPI ranks, array tasks) never take it for a user's folder",
          "[safety]") {
  // rank 0 of an mpirun opens the campaign folder while its workers check it; a worker
  // that read the marker half-written refused the folder as a user's and aborted the job
  // (a clean-clone CI run, mpirun -n 3, exit 2)
  const fs::path root = scratch("output_safety", "collection_race");
  int refused = 0;
  std::string why;
  for (int round = 0; round < 40; ++round) {
    const fs::path dir = root / fs::path("c").concat(std::to_string(round));
    std::atomic<bool> go{false};
    std::mutex m;
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
      threads.emplace_back([&, t] {
        while (!go) std::this_thread::yield();
        try {
          if (t % 2 == 0) {
            open_collection_folder(dir, "campaign");
          } else {
            for (int k = 0; k < 500; ++k) check_output_folder(dir.string(), {});
          }
        } catch (const std::exception& e) {
          const std::lock_guard<std::mutex> g(m);
          ++refused, why = e.what();
        }
      });
    go = true;
    for (std::thread& t : threads) t.join();
    INFO(why);
    CHECK(written_by_granlab(dir));
  }
  INFO(why);
  CHECK(refused == 0);
  // nothing left beside the folders but the folders
  for (const auto& e : fs::directory_iterator(root)) CHECK(e.path().filename().string().front() == 'c');
  // a user's empty folder is kept (marked, not replaced), and a name with a trailing slash
  // marks the folder itself
  const fs::path mine = root / "users_empty";
  fs::create_directories(mine);
  std::ofstream(root / "keep.txt") << "beside\n";
  const auto inode = [](const fs::path& p) {
    struct stat st {};
    stat(p.c_str(), &st);
    return st.st_ino;
  };
  const auto before = inode(mine);
  open_collection_folder(fs::path(mine.string() + "/"), "campaign");
  CHECK(inode(mine) == before);
  CHECK(written_by_granlab(mine));
  CHECK(read_text(root / "keep.txt") == "beside\n");
}
