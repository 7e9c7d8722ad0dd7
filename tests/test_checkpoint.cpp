// Checkpoint and restart (app/run_folder.hpp, lab/checkpoint.hpp): a world saved and
// loaded steps on bit for bit; a run killed at random moments resumes to the bytes of
// one never interrupted, on 1 and 2 threads; a stop signal leaves a checkpoint.
#include "app/campaign.hpp"
#include "cli.hpp"
#include "engine/state_io.hpp"
#include "lab/run.hpp"
#include "lab_fixtures.hpp"

#include <catch2/catch.hpp>
#include <hdf5.h>

#include <signal.h>

#include <chrono>
#include <cstring>
#include <map>
#include <random>
#include <thread>

using namespace granlab;
namespace fs = std::filesystem;

namespace {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0);
}

// Every dataset of an HDF5 file: its path and its raw bytes.
std::map<std::string, std::string> datasets(const fs::path& file) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  auto visit = [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    const hid_t set = H5Dopen2(obj, name, H5P_DEFAULT);
    const hid_t type = H5Dget_type(set);
    const hid_t space = H5Dget_space(set);
    const size_t bytes = H5Tget_size(type) * static_cast<size_t>(H5Sget_simple_extent_npoints(space));
    std::string buf(bytes, '\0');
    if (bytes) H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    (*static_cast<std::map<std::string, std::string>*>(data))[name] = buf;
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(set);
    return 0;
  };
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, visit, &out, H5O_INFO_BASIC);
  H5Fclose(f);
  return out;
}

// summary.json less the timings
Json summary_less_timings(const fs::path& run) {
  Json s = read_json_file((run / "summary.json").string());
  s.erase("wall_seconds");
  s.erase("phase_seconds");
  return s;
}

// The lab tests' specimen with rolling resistance, sheared under a membrane: the state
// a checkpoint must hold (springs, couples, servo and membrane) all in use.
Json checkpointed_run(long every) {
  Json c = test::small_run(R"({"type": "shear", "path": "true_triaxial", "b": 0.5, "axial_strain": 0.03,
                               "sigma3_boundary": "membrane"})");
  c["material"]["rolling_friction"] = 0.1;
  c["output"]["checkpoint_every"] = {{"steps", every}};
  c["output"]["frames"] = 6;
  return c;
}

// Runs `config` in `d` never interrupted (2 threads), then killed three times at random
// moments after a checkpoint (1, 2, 1 threads) and resumed (2 threads), and compares.
void kill_three_times_and_compare(const fs::path& d, const Json& config) {
  std::ofstream(d / "run.json") << config.dump(2);
  // the run never interrupted, on 2 threads
  REQUIRE(test::granlab_cli({"run", "-q", "-t", "2", "run.json", "-o", "reference"}, d).status == 0);
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(test::granlab_cli({"run", "-q", "-t", "1", "run.json", "-o", "timing"}, d).status == 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::random_device seed;
  std::mt19937 rng(seed());
  // each try is killed at a random moment after it has written a checkpoint of its own,
  // within a fifth of the run's time: three tries do not finish it
  std::uniform_real_distribution<double> when(0.0, 0.2);
  const fs::path checkpoint = d / "killed" / "run.partial" / "checkpoint.bin";
  // killed three times (SIGKILL: no chance to write anything), on 1, 2 and 1 threads
  std::vector<double> kills;
  for (const char* threads : {"1", "2", "1"}) {
    const auto before = fs::exists(checkpoint) ? fs::last_write_time(checkpoint) : fs::file_time_type::min();
    const pid_t pid = test::start_granlab({"run", "-q", "-t", threads, "run.json", "-o", "killed"}, d, d / "err.txt");
    for (int k = 0; k < 2000 && !(fs::exists(checkpoint) && fs::last_write_time(checkpoint) != before); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const double at = when(rng) * seconds;
    kills.push_back(at);
    std::this_thread::sleep_for(std::chrono::duration<double>(at));
    kill(pid, SIGKILL);
    const test::CliResult killed = test::wait_granlab(pid, d / "err.txt");
    INFO(killed.err);
    CHECK(killed.status == 128 + SIGKILL);
  }
  INFO("killed " << kills[0] << ", " << kills[1] << ", " << kills[2] << " s after a checkpoint, of a " << seconds
                 << " s run");
  REQUIRE(fs::exists(d / "killed" / "run.partial" / "checkpoint.bin"));
  CHECK_FALSE(fs::exists(d / "killed" / "run"));
  const test::CliResult r = test::granlab_cli({"run", "-q", "-t", "2", "run.json", "-o", "killed"}, d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const fs::path a = d / "reference" / "run", b = d / "killed" / "run";
  CHECK(test::read_text(a / "macro.csv") == test::read_text(b / "macro.csv"));
  CHECK(summary_less_timings(a) == summary_less_timings(b));
  const auto ha = datasets(a / "results.h5"), hb = datasets(b / "results.h5");
  CHECK(ha.size() > 20);  // macro columns, frames, bodies
  CHECK(ha == hb);
  CHECK_FALSE(fs::exists(b / "checkpoint.bin"));
  CHECK_FALSE(fs::exists(b / "frames"));
}


}  // namespace

TEST_CASE("a world saved and loaded steps on bit for bit as the saved one", "[checkpoint]") {
  RunDef def = test::small_run_def();
  def.material.rolling_friction = 0.1;
  Specimen sp = build_specimen(def);
  run_stages(def, sp, {});
  World& a = *sp.world;
  for (Wall& w : a.walls) w.velocity = 1e-4 * w.normal_sign();  // the walls squeeze
  for (int k = 0; k < 200; ++k) a.step();
  StateWriter out;
  a.save(out);
  World b;
  StateReader in(out.bytes());
  b.load(in);
  CHECK(in.done());
  for (int k = 0; k < 2000; ++k) a.step(), b.step();
  CHECK(a.step_count == b.step_count);
  CHECK(a.rebuild_count == b.rebuild_count);
  CHECK(a.rebuild_count > 1);
  CHECK(same_bytes(a.position, b.position));
  CHECK(same_bytes(a.orientation, b.orientation));
  CHECK(same_bytes(a.velocity, b.velocity));
  CHECK(same_bytes(a.ang_momentum, b.ang_momentum));
  CHECK(same_bytes(a.pairs.records, b.pairs.records));
  CHECK(same_bytes(a.pairs.couples, b.pairs.couples));
  CHECK(same_bytes(a.wall_contacts.records, b.wall_contacts.records));
  CHECK(std::memcmp(&a.energy, &b.energy, sizeof(Energy)) == 0);
  // a truncated state is refused, not read past its end
  const std::string cut = out.bytes().substr(0, out.bytes().size() / 2);
  StateReader short_in(cut);
  World c;
  CHECK_THROWS_AS(c.load(short_in), std::runtime_error);
}

TEST_CASE("a run killed at random moments three times resumes to the bytes of one never interrupted, on 1 and 2 threads",
          "[checkpoint]") {
  kill_three_times_and_compare(test::scratch("checkpoint", "kill"), checkpointed_run(1500));
}

TEST_CASE("a constant-volume run on a membrane laid on at consolidation, killed three times, resumes to the same bytes",
          "[checkpoint][membrane]") {
  // the membrane (kept by the bench across stages) and its pressure servo's integral
  Json c = test::small_run(R"({"type": "shear", "path": "constant_volume", "axial_strain": 0.01,
                               "sigma3_boundary": "membrane"})");
  c["stages"][2]["sigma3_boundary"] = "membrane";
  c["output"]["checkpoint_every"] = {{"steps", 1000}};
  kill_three_times_and_compare(test::scratch("checkpoint", "cv_membrane"), c);
}

TEST_CASE("a true triaxial run on membranes over the sigma2 and sigma3 faces, killed three times, resumes to the same bytes",
          "[checkpoint][membrane]") {
  Json c = test::small_run(R"({"type": "shear", "path": "true_triaxial", "b": 0.75, "axial_strain": 0.006,
                               "sigma3_boundary": "membrane", "sigma2_boundary": "membrane"})");
  c["output"]["checkpoint_every"] = {{"steps", 1000}};
  kill_three_times_and_compare(test::scratch("checkpoint", "sigma2_membrane"), c);
}

TEST_CASE("a prepare stage killed in its trials resumes to the bytes of one never interrupted", "[checkpoint]") {
  // the lab tests' spheres prepared to the middle of their void ratio range (0.868 to
  // 0.891 between compaction friction 0 and 0.5: a bisection of a few trials), then
  // sheared a little
  Json c = test::small_run(R"({"type": "shear", "path": "triaxial_compression", "axial_strain": 0.005})");
  c["stages"] = Json::array({Json{{"type", "prepare"}, {"void_ratio", 0.879}, {"stress", 1e5}, {"tolerance", 0.009},
                                   {"inertial_number", 1e-2}, {"trials", 6}},
                             c["stages"][3]});
  c["output"]["checkpoint_every"] = {{"steps", 1500}};
  kill_three_times_and_compare(test::scratch("checkpoint", "prepare"), c);
}

TEST_CASE("a stop signal leaves a checkpoint and exit 130, and a changed config starts over", "[checkpoint]") {
  const fs::path d = test::scratch("checkpoint", "stop");
  Json c = checkpointed_run(1000000);  // no checkpoint but the one the signal asks for
  std::ofstream(d / "run.json") << c.dump(2);
  const pid_t pid = test::start_granlab({"run", "-q", "run.json", "-o", "out"}, d, d / "err.txt");
  // wait until the shearing has begun (its first frame is spooled)
  for (int k = 0; k < 600 && !fs::exists(d / "out" / "run.partial" / "frames" / "000000.h5"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, SIGTERM);
  const test::CliResult stopped = test::wait_granlab(pid, d / "err.txt");
  INFO(stopped.err);
  CHECK(stopped.status == 130);
  CHECK(stopped.err.find("with a checkpoint") != std::string::npos);
  REQUIRE(fs::exists(d / "out" / "run.partial" / "checkpoint.bin"));
  // another config: the checkpoint is not this run's
  c["description"] = "changed";
  std::ofstream(d / "run.json") << c.dump(2);
  const test::CliResult again = test::granlab_cli({"run", "-q", "run.json", "-o", "out"}, d);
  CHECK(again.status == 0);
  CHECK(again.err.find("is of another config: starting over") != std::string::npos);
  CHECK(fs::exists(d / "out" / "run" / "summary.json"));
}

TEST_CASE("a stop signal ends the whole campaign: no run starts after the one it stopped, on one job or two",
          "[checkpoint][campaign]") {
  for (const char* jobs : {"1", "2"}) {
    INFO("jobs " << jobs);
    const fs::path d = test::scratch("checkpoint", std::string("stop_campaign_") + jobs);
    Json c = checkpointed_run(1000000);
    c["sweep"] = {{"/specimen/seed", {5, 6, 7}}};
    std::ofstream(d / "run.json") << c.dump(2);
    const pid_t pid = test::start_granlab({"run", "-q", "-j", jobs, "run.json", "-o", "out"}, d, d / "err.txt");
    for (int k = 0; k < 600 && !fs::exists(d / "out" / "seed=5.partial" / "frames" / "000000.h5"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    kill(pid, SIGTERM);
    const test::CliResult stopped = test::wait_granlab(pid, d / "err.txt");
    INFO(stopped.err);
    CHECK(stopped.status == 130);
    CHECK(fs::exists(d / "out" / "seed=5.partial" / "checkpoint.bin"));
    // seed 7 waits behind seeds 5 and 6 (one job) or behind both (two): never started
    CHECK_FALSE(fs::exists(d / "out" / "seed=7.partial"));
    CHECK_FALSE(fs::exists(d / "out" / "seed=7"));
    if (std::string(jobs) == "1") CHECK_FALSE(fs::exists(d / "out" / "seed=6.partial"));
  }
}

TEST_CASE("runs that differ only in their shear stage prepare once and give the bytes of runs that prepared alone",
          "[checkpoint][campaign]") {
  const fs::path d = test::scratch("checkpoint", "shared");
  Json c = test::small_run(R"({"type": "shear", "path": "true_triaxial", "b": 0.5, "axial_strain": 0.01})");
  c["output"]["frames"] = 2;
  Json sweep = c, first = c, second = c;
  sweep["sweep"] = {{"/stages/3/b", {0.25, 0.75}}};
  first["sweep"] = {{"/stages/3/b", {0.25}}};
  second["sweep"] = {{"/stages/3/b", {0.75}}};
  std::ofstream(d / "sweep.json") << sweep.dump();
  std::ofstream(d / "first.json") << first.dump();
  std::ofstream(d / "second.json") << second.dump();
  const test::CliResult shared = test::granlab_cli({"run", "sweep.json", "-o", "shared"}, d);
  INFO(shared.err);
  REQUIRE(shared.status == 0);
  CHECK(shared.err.find("1 preparation(s) shared") != std::string::npos);
  // each alone: a campaign of one run prepares its own specimen
  REQUIRE(test::granlab_cli({"run", "-q", "first.json", "-o", "alone"}, d).status == 0);
  REQUIRE(test::granlab_cli({"run", "-q", "second.json", "-o", "alone"}, d).status == 0);
  CHECK_FALSE(fs::exists(d / "alone" / ".prepared"));
  for (const char* run : {"b=0.25", "b=0.75"}) {
    INFO(run);
    const fs::path a = d / "shared" / run, b = d / "alone" / run;
    CHECK(test::read_text(a / "macro.csv") == test::read_text(b / "macro.csv"));
    CHECK(summary_less_timings(a) == summary_less_timings(b));
    CHECK(datasets(a / "results.h5") == datasets(b / "results.h5"));
  }
  CHECK(test::read_text(d / "shared" / "b=0.25" / "macro.csv") != test::read_text(d / "shared" / "b=0.75" / "macro.csv"));
}

TEST_CASE("a shear stage's own friction leaves the preparation alone: a kept preparation serves a later campaign, "
          "to the bytes of runs that prepared their own",
          "[checkpoint][campaign]") {
  // what a calibration fitting the shearing's friction does between its evaluations
  const fs::path d = test::scratch("checkpoint", "kept");
  Json c = test::small_run(R"({"type": "shear", "path": "triaxial_compression", "axial_strain": 0.03})");
  c["output"]["frames"] = 1;
  c["stages"][3]["friction"] = 0.5;
  auto campaign = [&](double mu) {
    Json x = c;
    x["sweep"] = {{"/stages/3/friction", {mu}}};
    return x;
  };
  auto run = [&](double mu, const fs::path& dir, bool keep) {
    CampaignOptions opt;
    opt.log_runs = false;
    opt.jobs = 1;
    opt.keep_preparations = keep;
    const Json x = campaign(mu);
    REQUIRE(run_campaign(expand_campaign(x), x, dir.string(), opt) == 0);
  };
  auto prepared = [](const fs::path& dir) {
    size_t n = 0;
    if (fs::exists(dir / ".prepared"))
      for (const auto& e : fs::directory_iterator(dir / ".prepared")) n += e.is_directory();
    return n;
  };
  run(0.2, d / "kept", true);
  CHECK(prepared(d / "kept") == 1);
  run(0.6, d / "kept", true);
  CHECK(prepared(d / "kept") == 1);  // the second campaign prepared nothing
  run(0.2, d / "alone", false);
  run(0.6, d / "alone", false);
  CHECK(prepared(d / "alone") == 0);
  for (const char* name : {"friction=0.2", "friction=0.6"}) {
    INFO(name);
    const fs::path a = d / "kept" / name, b = d / "alone" / name;
    CHECK(test::read_text(a / "macro.csv") == test::read_text(b / "macro.csv"));
    CHECK(summary_less_timings(a) == summary_less_timings(b));
  }
  // the records before the shearing are the same specimen's; the shearing is not
  const std::string lo = test::read_text(d / "alone" / "friction=0.2" / "macro.csv");
  const std::string hi = test::read_text(d / "alone" / "friction=0.6" / "macro.csv");
  const size_t shear = lo.find(",shear");
  REQUIRE(shear != std::string::npos);
  CHECK(lo.substr(0, shear) == hi.substr(0, shear));
  // and the friction acts while shearing: spheres' peak friction angle rises with mu
  // (21 to 27 deg from mu 0.3 to 0.6 on this specimen to 5 %, CALIBRATION.md)
  const Json s_lo = read_json_file((d / "alone" / "friction=0.2" / "summary.json").string());
  const Json s_hi = read_json_file((d / "alone" / "friction=0.6" / "summary.json").string());
  CHECK(s_lo.at("e0") == s_hi.at("e0"));
  CHECK(s_hi.at("phi_max_deg").get<double>() > s_lo.at("phi_max_deg").get<double>() + 2);  // 21.6 against 17.6
}
