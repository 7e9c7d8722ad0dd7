#include "run_folder.hpp"

#include "../analysis/hdf5_output.hpp"
#include "output_folder.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace granlab {

namespace fs = std::filesystem;

RunSummary run_to_folder(const RunDef& def, const Json& config, const std::string& dir,
                         const std::function<void(const Progress&)>& progress, const std::function<void()>& tick) {
  const fs::path final_dir = output_path(dir);
  const fs::path partial = begin_output(final_dir, "run");
  std::ofstream(partial / "config.json") << config.dump(2) << '\n';
  std::vector<std::vector<double>> rows;
  std::vector<int> stages;
  std::FILE* csv = std::fopen((partial / "macro.csv").c_str(), "w");
  if (!csv) throw std::runtime_error("cannot write " + (partial / "macro.csv").string());
  std::fputs("step,time,stage", csv);
  for (size_t c = 2; c < macro_columns().size(); ++c) std::fprintf(csv, ",%s", macro_columns()[c].c_str());
  std::fputc('\n', csv);
  RunSummary sum;
  try {
    ResultsFile h5((partial / "results.h5").string(), config.dump(), GRANLAB_VERSION);
    Specimen sp = build_specimen(def);
    RunCallbacks cb;
    cb.record = [&](const MacroRow& r) {
      const std::vector<double> v = macro_values(r.state);
      std::string label = stage_label(def.stages[r.stage]);
      std::replace(label.begin(), label.end(), ' ', '_');
      std::fprintf(csv, "%llu,%.10g,%s", static_cast<unsigned long long>(v[0]), v[1], label.c_str());
      for (size_t c = 2; c < v.size(); ++c) std::fprintf(csv, ",%.10g", v[c]);
      std::fputc('\n', csv);
      rows.push_back(v);
      stages.push_back(r.stage);
    };
    cb.frame = [&](const World& w) { h5.write_frame(w); };
    cb.shear_start = [&](const World& w) { h5.write_shear_start(w); };
    cb.progress = progress;
    cb.tick = tick;
    sum = run_stages(def, sp, cb);
    h5.write_macro(macro_columns(), rows, stages);
    h5.write_xdmf((partial / "results.xmf").string(), "results.h5");
    h5.close();
  } catch (...) {
    std::fclose(csv);
    fail_output(partial, final_dir);
    throw;
  }
  std::fclose(csv);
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
