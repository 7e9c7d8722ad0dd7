#include "run_folder.hpp"

#include "../analysis/hdf5_output.hpp"
#include "../engine/state_io.hpp"
#include "../lab/checkpoint.hpp"
#include "output_folder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <iterator>
#include <optional>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace granlab {

namespace fs = std::filesystem;

namespace {

constexpr const char* kCheckpointFile = "checkpoint.bin";
constexpr const char* kCheckpointMagic = "granlab checkpoint";

std::atomic<int> stop_signal{0};
void on_stop(int signo) { stop_signal.store(signo); }

// SIGTERM and SIGINT ask the run to stop at its next step with a checkpoint; the former
// handlers come back with the end of the run.
class StopHandlers {
 public:
  StopHandlers() {
    struct sigaction a {};
    a.sa_handler = on_stop;
    sigemptyset(&a.sa_mask);
    a.sa_flags = SA_RESTART;
    sigaction(SIGTERM, &a, &old_term_);
    sigaction(SIGINT, &a, &old_int_);
  }
  ~StopHandlers() {
    sigaction(SIGTERM, &old_term_, nullptr);
    sigaction(SIGINT, &old_int_, nullptr);
  }

 private:
  struct sigaction old_term_ {}, old_int_ {};
};

// What the folder holds of a run besides the lab's state: the records so far.
struct Records {
  uint64_t csv_bytes = 0;
  std::vector<std::vector<double>> rows;
  std::vector<int> stages;
};

void put_records(StateWriter& out, const Records& r, const ResultsFile& h5) {
  out.put(r.csv_bytes);
  out.put<uint64_t>(r.rows.size());
  for (const std::vector<double>& row : r.rows) out.put(row);
  out.put(r.stages);
  out.put<uint64_t>(h5.frames().size());
  for (const ResultsFile::Frame& f : h5.frames()) out.put(f.group), out.put(f.time), out.put(f.n);
  out.put(h5.bodies_written());
}

void get_records(StateReader& in, Records& r, ResultsFile& h5) {
  in.get(r.csv_bytes);
  r.rows.resize(in.get<uint64_t>());
  for (std::vector<double>& row : r.rows) in.get(row);
  in.get(r.stages);
  std::vector<ResultsFile::Frame> frames(in.get<uint64_t>());
  for (ResultsFile::Frame& f : frames) in.get(f.group), in.get(f.time), in.get(f.n);
  h5.keep_frames(frames, in.get<bool>());
}

// The checkpoint's bytes when DIR.partial holds one of this config by this build (else
// empty, and `why` says why not when there was one).
std::string resumable(const fs::path& partial, const std::string& config_text, std::string& why) {
  const fs::path file = partial / kCheckpointFile;
  if (!written_by_granlab(partial) || !fs::is_regular_file(file)) return {};
  std::ifstream in(file, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    StateReader head(bytes);
    std::string magic, hash, version;
    head.get(magic), head.get(hash), head.get(version);
    if (magic != kCheckpointMagic) why = "is not a checkpoint";
    else if (hash != text_hash(config_text)) why = "is of another config";
    else if (version != GRANLAB_VERSION) why = "was written by granlab " + version;
  } catch (const std::exception&) {
    why = "is truncated";
  }
  return why.empty() ? bytes : std::string();
}

void write_file_atomically(const fs::path& file, const std::string& bytes) {
  const fs::path tmp = file.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string());
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t k = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      ::close(fd);
      throw std::runtime_error("cannot write " + tmp.string());
    }
    done += static_cast<size_t>(k);
  }
  ::fsync(fd);
  ::close(fd);
  fs::rename(tmp, file);
}

}  // namespace

RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress, const std::function<void()>& tick) {
  const fs::path final_dir = output_path(dir);
  const fs::path partial_dir = final_dir.string() + ".partial";
  const std::string config_text = config.dump();
  std::string why;
  const std::string checkpoint = resumable(partial_dir, config_text, why);
  if (!why.empty()) std::fprintf(stderr, "granlab: %s/%s %s: starting over\n", partial_dir.c_str(), kCheckpointFile, why.c_str());
  const bool resume = !checkpoint.empty();
  const fs::path partial = resume ? partial_dir : begin_output(final_dir, "run");
  Records records;
  std::FILE* csv = nullptr;
  if (!resume) {
    std::ofstream(partial / "config.json") << config.dump(2) << '\n';
    csv = std::fopen((partial / "macro.csv").c_str(), "w");
    if (!csv) throw std::runtime_error("cannot write " + (partial / "macro.csv").string());
    std::fputs("step,time,stage", csv);
    for (size_t c = 2; c < macro_columns().size(); ++c) std::fprintf(csv, ",%s", macro_columns()[c].c_str());
    std::fputc('\n', csv);
  }
  const StopHandlers stop_handlers;
  stop_signal.store(0);
  RunSummary sum;
  try {
    ResultsFile h5((partial / "results.h5").string(), config_text, GRANLAB_VERSION, (partial / "frames").string());
    std::optional<StateReader> state;
    if (resume) {
      state.emplace(checkpoint);
      std::string skip;
      state->get(skip), state->get(skip), state->get(skip);
      get_records(*state, records, h5);
      // the records after the checkpoint are written again
      fs::resize_file(partial / "macro.csv", records.csv_bytes);
      // "r+" and a seek, not "a": ftell of a stream opened to append need not say where its end is
      csv = std::fopen((partial / "macro.csv").c_str(), "r+");
      if (!csv || std::fseek(csv, 0, SEEK_END) != 0) throw std::runtime_error("cannot write " + (partial / "macro.csv").string());
    }
    RunCallbacks cb;
    cb.record = [&](const MacroRow& r) {
      const std::vector<double> v = macro_values(r.state);
      std::string label = stage_label(def.stages[r.stage]);
      std::replace(label.begin(), label.end(), ' ', '_');
      std::fprintf(csv, "%llu,%.10g,%s", static_cast<unsigned long long>(v[0]), v[1], label.c_str());
      for (size_t c = 2; c < v.size(); ++c) std::fprintf(csv, ",%.10g", v[c]);
      std::fputc('\n', csv);
      records.rows.push_back(v);
      records.stages.push_back(r.stage);
    };
    cb.frame = [&](const World& w) { h5.write_frame(w); };
    cb.shear_start = [&](const World& w) { h5.write_shear_start(w); };
    cb.progress = progress;
    cb.tick = tick;
    // checkpoints: every checkpoint_steps steps, or checkpoint_seconds of wall time
    // (the clock read every 64 pause points), and at a stop signal
    uint64_t last_step = 0;
    auto last_time = std::chrono::steady_clock::now();
    long calls = 0;
    bool first = true;
    cb.pause = [&](const Bench& b, long next_step, bool restart_stage) {
      if (first) last_step = b.w.step_count, first = false;
      const bool stop = stop_signal.load() != 0;
      bool due = stop;
      if (!due && def.output.checkpoint_steps > 0)
        due = b.w.step_count - last_step >= static_cast<uint64_t>(def.output.checkpoint_steps);
      else if (!due && ++calls % 64 == 0)
        due = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_time).count() >= def.output.checkpoint_seconds;
      if (!due) return false;
      std::fflush(csv);
      records.csv_bytes = static_cast<uint64_t>(std::ftell(csv));
      StateWriter out;
      out.put(std::string(kCheckpointMagic)), out.put(text_hash(config_text)), out.put(std::string(GRANLAB_VERSION));
      put_records(out, records, h5);
      save_run_state(out, b, next_step, restart_stage);
      write_file_atomically(partial / kCheckpointFile, out.bytes());
      last_step = b.w.step_count;
      last_time = std::chrono::steady_clock::now();
      return stop;
    };
    if (resume) {
      Specimen sp;
      sum = resume_stages(def, sp, cb, *state);
    } else {
      Specimen sp = build_specimen(def);
      sum = run_stages(def, sp, cb);
    }
    h5.write_macro(macro_columns(), records.rows, records.stages);
    h5.write_xdmf((partial / "results.xmf").string(), "results.h5");
    h5.close();
  } catch (const RunInterrupted&) {
    if (csv) std::fclose(csv);
    throw;  // DIR.partial stays, with its checkpoint: the next run continues from it
  } catch (...) {
    if (csv) std::fclose(csv);
    fail_output(partial, final_dir);
    throw;
  }
  std::fclose(csv);
  fs::remove(partial / kCheckpointFile);
  Json s = {{"e0", sum.e0},
            {"phi_max_deg", sum.phi_max_deg},
            {"eps_a_at_peak", sum.eps_a_at_peak},
            {"psi_max_deg", sum.psi_max_deg},
            {"final_void_ratio", sum.final_void_ratio},
            {"steps", sum.steps},
            {"wall_seconds", sum.wall_seconds},
            {"inertial_number", sum.inertial_number},
            {"kappa", sum.kappa},
            {"mean_b", sum.mean_b},
            {"max_sigma3_error", sum.servo_sigma3 ? Json(sum.max_sigma3_error) : Json(nullptr)},
            {"max_b_error", sum.servo_b ? Json(sum.max_b_error) : Json(nullptr)},
            {"max_sigma3_error_step", sum.servo_sigma3 ? Json(sum.max_sigma3_error_step) : Json(nullptr)},
            {"max_b_error_step", sum.servo_b ? Json(sum.max_b_error_step) : Json(nullptr)},
            {"d50", sum.d50},
            {"prepared_void_ratio", sum.prepared_void_ratio},
            {"compaction_friction", sum.compaction_friction},
            // where the time went: the step's phases, and the rest (servo, records,
            // frames with their Voronoi cells, preparation trials' copies)
            {"phase_seconds", {{"neighbours", sum.phases.neighbours},
                               {"forces", sum.phases.forces},
                               {"bodies", sum.phases.bodies},
                               {"other", sum.wall_seconds - sum.phases.neighbours - sum.phases.forces - sum.phases.bodies}}},
            {"version", GRANLAB_VERSION}};
  std::ofstream(partial / "summary.json") << s.dump(2) << '\n';
  write_manifest(partial);
  commit_output(partial, final_dir);
  return sum;
}

}  // namespace granlab
