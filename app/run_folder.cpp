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
#include <cmath>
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


// The records, frames and checkpoints of one run as it goes, into its DIR.partial.
class RunWriter {
 public:
  RunWriter(const RunDef& def, const std::string& config_text, const fs::path& partial)
      : def_(def), config_text_(config_text), partial_(partial),
        h5_((partial / "results.h5").string(), config_text, GRANLAB_VERSION, (partial / "frames").string()) {}
  ~RunWriter() {
    if (csv_) std::fclose(csv_);
  }

  // A new macro.csv with its header.
  void start_csv() {
    csv_ = std::fopen((partial_ / "macro.csv").c_str(), "w");
    if (!csv_) throw std::runtime_error("cannot write " + (partial_ / "macro.csv").string());
    std::fputs("step,time,stage", csv_);
    for (size_t c = 2; c < macro_columns().size(); ++c) std::fprintf(csv_, ",%s", macro_columns()[c].c_str());
    std::fputc('\n', csv_);
  }
  // From a checkpoint's bytes (its header read by the caller): the records, macro.csv
  // cut back to their length, the later frames dropped. Returns the lab's state.
  void continue_from(StateReader& in) {
    get_records(in, records_, h5_);
    fs::resize_file(partial_ / "macro.csv", records_.csv_bytes);
    // "r+" and a seek, not "a": ftell of a stream opened to append need not say where its end is
    csv_ = std::fopen((partial_ / "macro.csv").c_str(), "r+");
    if (!csv_ || std::fseek(csv_, 0, SEEK_END) != 0) throw std::runtime_error("cannot write " + (partial_ / "macro.csv").string());
  }
  RunCallbacks callbacks(const std::function<void(const Progress&)>& progress, const std::function<void()>& tick) {
    RunCallbacks cb;
    cb.record = [this](const MacroRow& r) {
      const std::vector<double> v = macro_values(r.state);
      std::string label = stage_label(def_.stages[r.stage]);
      std::replace(label.begin(), label.end(), ' ', '_');
      std::fprintf(csv_, "%llu,%.10g,%s", static_cast<unsigned long long>(v[0]), v[1], label.c_str());
      for (size_t c = 2; c < v.size(); ++c) std::fprintf(csv_, ",%.10g", v[c]);
      std::fputc('\n', csv_);
      records_.rows.push_back(v);
      records_.stages.push_back(r.stage);
    };
    cb.frame = [this](const World& w) { h5_.write_frame(w); };
    cb.shear_start = [this](const World& w) { h5_.write_shear_start(w); };
    cb.progress = progress;
    cb.tick = tick;
    // checkpoints: every checkpoint_steps steps (pause points: a step of the specimen or
    // of a prepare stage's trial), or checkpoint_seconds of wall time (the clock read
    // every 64 pause points), and at a stop signal
    cb.pause = [this](const Bench& b, long next_step) {
      const bool stop = stop_signal.load() != 0;
      bool due = stop;
      ++calls_;
      if (!due && def_.output.checkpoint_steps > 0)
        due = calls_ - last_call_ >= def_.output.checkpoint_steps;
      else if (!due && calls_ % 64 == 0)
        due = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_time_).count() >=
              def_.output.checkpoint_seconds;
      if (!due) return false;
      save(partial_ / kCheckpointFile, text_hash(config_text_), b, next_step);
      last_call_ = calls_;
      last_time_ = std::chrono::steady_clock::now();
      return stop;
    };
    return cb;
  }
  // The state into `file` (written to .tmp and renamed), its header naming `identity`.
  void save(const fs::path& file, const std::string& identity, const Bench& b, long next_step) {
    std::fflush(csv_);
    records_.csv_bytes = static_cast<uint64_t>(std::ftell(csv_));
    StateWriter out;
    out.put(std::string(kCheckpointMagic)), out.put(identity), out.put(std::string(GRANLAB_VERSION));
    put_records(out, records_, h5_);
    save_run_state(out, b, next_step);
    write_file_atomically(file, out.bytes());
  }
  // results.h5 and results.xmf, whole; the checkpoint removed.
  void finish() {
    h5_.write_macro(macro_columns(), records_.rows, records_.stages);
    h5_.write_xdmf((partial_ / "results.xmf").string(), "results.h5");
    h5_.close();
    std::fclose(csv_);
    csv_ = nullptr;
    fs::remove(partial_ / kCheckpointFile);
  }
  void close_csv() {
    if (csv_) std::fclose(csv_);
    csv_ = nullptr;
  }

 private:
  const RunDef& def_;
  const std::string& config_text_;
  fs::path partial_;
  ResultsFile h5_;
  std::FILE* csv_ = nullptr;
  Records records_;
  std::chrono::steady_clock::time_point last_time_ = std::chrono::steady_clock::now();
  long calls_ = 0, last_call_ = 0;  // pause points in this session, and at the last checkpoint
};

// The bytes of a checkpoint file when its header names `identity` and this build (else
// empty, and `why` says why not when there was a file).
std::string checkpoint_bytes(const fs::path& file, const std::string& identity, std::string& why) {
  if (!fs::is_regular_file(file)) return {};
  std::ifstream in(file, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    StateReader head(bytes);
    std::string magic, id, version;
    head.get(magic), head.get(id), head.get(version);
    if (magic != kCheckpointMagic) why = "is not a checkpoint";
    else if (id != identity) why = "is of another config";
    else if (version != GRANLAB_VERSION) why = "was written by granlab " + version;
  } catch (const std::exception&) {
    why = "is truncated";
  }
  return why.empty() ? bytes : std::string();
}

// A reader past a checkpoint's header.
StateReader past_header(const std::string& bytes) {
  StateReader in(bytes);
  std::string skip;
  in.get(skip), in.get(skip), in.get(skip);
  return in;
}

}  // namespace

void prepare_to_folder(const RunDef& def, const Json& config, const PreparedSpecimen& p,
                       const std::function<void()>& tick) {
  const fs::path final_dir = output_path(p.dir);
  const fs::path partial = begin_output(final_dir, "prepared specimen");
  const std::string config_text = config.dump();
  std::ofstream(partial / "config.json") << config.dump(2) << '\n';
  try {
    RunWriter writer(def, config_text, partial);
    writer.start_csv();
    RunCallbacks cb = writer.callbacks({}, tick);
    cb.pause = {};
    cb.before_stage = [&](const Bench& b) {
      if (!std::holds_alternative<ShearDef>(def.stages[b.stage])) return false;
      writer.save(partial / kPreparedFile, p.key, b, 0);
      return true;
    };
    Specimen sp = build_specimen(def);
    try {
      run_stages(def, sp, cb);
      throw std::runtime_error("a shared preparation needs a shear stage");
    } catch (const RunInterrupted&) {
      // stopped at the shear stage's start, its state saved
    }
    writer.close_csv();
    fs::remove(partial / "frames");  // the frame spool, empty before shearing
  } catch (...) {
    fail_output(partial, final_dir);
    throw;
  }
  commit_output(partial, final_dir);
}

RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress, const std::function<void()>& tick,
                         const PreparedSpecimen* from) {
  const fs::path final_dir = output_path(dir);
  const fs::path partial_dir = final_dir.string() + ".partial";
  const std::string config_text = config.dump();
  std::string why;
  std::string checkpoint =
      written_by_granlab(partial_dir) ? checkpoint_bytes(partial_dir / kCheckpointFile, text_hash(config_text), why) : "";
  if (!why.empty())
    std::fprintf(stderr, "granlab: %s/%s %s: starting over\n", partial_dir.c_str(), kCheckpointFile, why.c_str());
  const bool resume = !checkpoint.empty();
  const fs::path partial = resume ? partial_dir : begin_output(final_dir, "run");
  if (!resume) std::ofstream(partial / "config.json") << config.dump(2) << '\n';
  if (!resume && from) {
    // the shared preparation's state and records, as this run's own checkpoint at its shear stage
    std::string not_it;
    checkpoint = checkpoint_bytes(fs::path(from->dir) / kPreparedFile, from->key, not_it);
    if (checkpoint.empty()) throw std::runtime_error("the prepared specimen " + from->dir + " " + (not_it.empty() ? "is missing" : not_it));
    fs::copy_file(fs::path(from->dir) / "macro.csv", partial / "macro.csv");
  }
  const StopHandlers stop_handlers;
  stop_signal.store(0);
  RunSummary sum;
  try {
    RunWriter writer(def, config_text, partial);
    const RunCallbacks cb = writer.callbacks(progress, tick);
    if (!checkpoint.empty()) {
      StateReader in = past_header(checkpoint);
      writer.continue_from(in);
      Specimen sp;
      sum = resume_stages(def, sp, cb, in);
    } else {
      writer.start_csv();
      Specimen sp = build_specimen(def);
      sum = run_stages(def, sp, cb);
    }
    writer.finish();
  } catch (const RunInterrupted&) {
    throw;  // DIR.partial stays, with its checkpoint: the next run continues from it
  } catch (...) {
    fail_output(partial, final_dir);
    throw;
  }
  Json s = {{"e0", sum.e0},
            {"phi_max_deg", sum.phi_max_deg},
            {"eps_a_at_peak", sum.eps_a_at_peak},
            {"psi_max_deg", sum.psi_max_deg},
            {"final_void_ratio", sum.final_void_ratio},
            {"steps", sum.steps},
            {"wall_seconds", sum.wall_seconds},
            {"inertial_number", sum.inertial_number},
            {"kappa", sum.kappa},
            {"wave_transit_strain", sum.wave_transit_strain},
            {"shear_ramp_strain", sum.shear_ramp_strain},
            {"mean_b", sum.mean_b},
            {"max_sigma3_error", sum.servo_sigma3 ? Json(sum.max_sigma3_error) : Json(nullptr)},
            {"max_b_error", sum.servo_b ? Json(sum.max_b_error) : Json(nullptr)},
            {"max_sigma3_error_step", sum.servo_sigma3 ? Json(sum.max_sigma3_error_step) : Json(nullptr)},
            {"max_b_error_step", sum.servo_b ? Json(sum.max_b_error_step) : Json(nullptr)},
            {"max_volume_error", sum.constant_volume ? Json(sum.max_volume_error) : Json(nullptr)},
            {"d50", sum.d50},
            {"prepared_void_ratio", sum.prepared_void_ratio},
            {"compaction_friction", sum.compaction_friction},
            // a prepare stage's own densest and loosest packings, and the Dr reached between them
            {"prepared_e_range", sum.prepared_e_loosest > 0 ? Json::array({sum.prepared_e_densest, sum.prepared_e_loosest}) : Json(nullptr)},
            {"prepared_relative_density", std::isfinite(sum.prepared_relative_density) ? Json(sum.prepared_relative_density) : Json(nullptr)},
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
