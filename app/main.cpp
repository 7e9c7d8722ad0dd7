// granlab -- the command line of the virtual soil laboratory.
//   granlab run CAMPAIGN.json -o DIR      run a campaign of laboratory tests
//   granlab run CAMPAIGN.json -o DIR --slurm   write it as a Slurm job array (--task K: one run)
//   granlab simulate SCENE.json -o DIR    run a DEM scene (engine verification cases)
//   granlab shape TEMPLATE.json           sphericity and angularity of a clump template
//   granlab shape --sphericity S --angularity A   search a four-sphere clump for them
//   granlab band SOURCE -o DIR            the shear band of a run (results.h5) or a CSV
//   granlab report DIR                    curves, bands and one table for a campaign
//   granlab calibrate CALIBRATION.json -o DIR   fit, residual, traced effect, error before and after
//   granlab study DIR... -o OUT           the seed study's conclusions point by point (SEED_STUDY.md)
// Exit status: 0 done, 2 bad input (the message names the JSON path, the file and line,
// or the option), 3 the run went unstable (the message says what was seen), 1 anything else.
#include "campaign.hpp"
#include "band_tool.hpp"
#include "config/calibrate_config.hpp"
#include "calibrate_tool.hpp"
#include "config/scene.hpp"
#include "../calibrate/measured.hpp"
#include "config/json_reader.hpp"
#include "output_folder.hpp"
#include "report.hpp"
#include "shape_tool.hpp"
#include "simulate.hpp"
#include "study_tool.hpp"
#include "mpi_runner.hpp"
#include "slurm.hpp"

#include "../engine/world.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace {

int granlab_main(int argc, char** argv, bool mpi) {
  CLI::App app{"granlab " GRANLAB_VERSION
               " -- a multi-sphere DEM engine and virtual soil laboratory"};
  app.require_subcommand(1);

  std::string scene, out_dir;
  CLI::App* sim = app.add_subcommand("simulate", "Run a DEM scene from JSON and record bodies, walls and energy as CSV");
  sim->add_option("scene", scene, "Scene file (JSON; format in app/config/scene.hpp and README)")
      ->required()
      ->check(CLI::ExistingFile);
  sim->add_option("-o,--output", out_dir, "Output folder (replaced only when the run completes)")->required();

  std::string campaign_file, campaign_dir;
  int jobs = 0, threads = 0;
  bool force = false, quiet = false;
  CLI::App* run = app.add_subcommand("run", "Run a campaign of laboratory tests (specimen, stages, sweep) from JSON");
  run->add_option("campaign", campaign_file, "Campaign file (JSON; format in app/config/run_config.hpp, examples/)")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("-o,--output", campaign_dir, "Output folder: one sub-folder per run")->required();
  run->add_option("-j,--jobs", jobs, "Runs at a time (default: one per core)")->check(CLI::PositiveNumber);
  run->add_option("-t,--threads", threads, "Cores to use in all, shared by the runs in progress (default: all; under mpirun: per rank)")
      ->check(CLI::PositiveNumber);
  run->add_flag("--force", force, "Rerun runs that are already complete");
  run->add_flag("-q,--quiet", quiet, "No progress lines");
  bool timers = false, check_only = false;
  const char* check_help = "Read and validate the input and the output folder, say what would run, write nothing";
  run->add_flag("--check", check_only, check_help);
  sim->add_flag("--check", check_only, check_help);
  run->add_flag("--timers", timers, "Print where each run's time went (phases of the step; also in summary.json)");
  std::vector<std::string> only;
  run->add_option("--only", only,
                  "Run only the runs whose names match this pattern (* and ?, as in 'seed=1_*'; repeat it for several): "
                  "the campaign's other runs are left as they are");
  long task = -1;
  int cpus_per_task = 1;
  bool slurm = false, submit = false;
  run->add_option("--task", task, "Run only the run with this index (0-based, the campaign's order): a Slurm array task")
      ->check(CLI::NonNegativeNumber);
  CLI::Option* slurm_flag =
      run->add_flag("--slurm", slurm, "Write DIR/slurm/array.sh, a Slurm job array of one task per run, and print its sbatch command");
  run->add_option("--cpus-per-task", cpus_per_task, "--slurm: cores per array task (OpenMP threads of its run)")
      ->check(CLI::PositiveNumber)
      ->needs(slurm_flag);
  run->add_flag("--submit", submit, "--slurm: submit the array with sbatch")->needs(slurm_flag);

  std::string shape_file;
  double target_sphericity = -1, target_angularity = -1;
  CLI::App* shape = app.add_subcommand(
      "shape", "Print a clump template's sphericity and angularity (JSON), or search a four-sphere clump for given ones");
  shape->add_option("template", shape_file, "Template file {\"spheres\": [[x, y, z, r], ...]}")->check(CLI::ExistingFile);
  CLI::Option* want_psi = shape->add_option("--sphericity", target_sphericity, "Search: target Krumbein sphericity (0-1]");
  CLI::Option* want_ai = shape->add_option("--angularity", target_angularity, "Search: target angularity, degrees");
  want_psi->needs(want_ai);
  want_ai->needs(want_psi);

  std::string band_source, band_dir;
  granlab::BandToolOptions band_opt;
  CLI::App* band = app.add_subcommand(
      "band", "Detect the shear band in a particle rotation field: band.json, rotation maps, inside/outside statistics");
  band->add_option("source", band_source,
                   "A run folder, its results.h5, or a CSV with columns x, y, z, rx, ry, rz, d (initial centroid, "
                   "accumulated rotation vector, diameter)")
      ->required()
      ->check(CLI::ExistingPath);
  band->add_option("-o,--output", band_dir, "Output folder")->required();
  band->add_option("--frame", band_opt.frame, "results.h5 frame (default: the last)");
  band->add_option("--since", band_opt.since, "results.h5: analyse the increment from this earlier frame");
  band->add_option("--phi", band_opt.phi_deg, "Peak friction angle, deg, for the theory angles (default: summary.json)");
  band->add_option("--psi", band_opt.psi_deg, "Peak dilatancy angle, deg (default: summary.json)");
  bool no_plots = false;
  band->add_flag("--no-plots", no_plots, "Skip the gnuplot pictures");
  bool plain_search = false;
  band->add_flag("--keep-height-profile", plain_search,
                 "Search the rotation ranks as they are, without removing their mean at each height (the detector before session 8)");

  std::string report_dir;
  granlab::ReportOptions report_opt;
  bool report_no_plots = false;
  CLI::App* report = app.add_subcommand(
      "report", "Write DIR/report.html and report.md: curves of every run, each run's band, one table row per run");
  report->add_option("dir", report_dir, "A campaign folder (granlab run -o DIR) or one run's folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  report->add_flag("--redo-bands", report_opt.redo_bands, "Redo the band analysis of every run");
  report->add_option("--since", report_opt.band_since, "Band analysis of the increment from this frame");
  report->add_flag("--no-plots", report_no_plots, "Skip the gnuplot pictures");

  std::vector<std::string> study_dirs;
  std::string study_out;
  bool study_no_plots = false;
  CLI::App* study = app.add_subcommand(
      "study", "Judge the seed study's conclusions from its campaigns (examples/seed_study/): SEED_STUDY.md, study.json, figures/");
  study->add_option("dir", study_dirs,
                    "The study's folders: campaign folders b_sweep, plane_strain, shapes, confinement, constant_volume, "
                    "of runs or of study records (the first folder's run wins a name)")
      ->required()
      ->check(CLI::ExistingDirectory);
  study->add_option("-o,--output", study_out, "Output folder: SEED_STUDY.md, study.json, figures/")->required();
  study->add_flag("--no-plots", study_no_plots, "Skip the gnuplot pictures");

  std::string calibration_file, calibration_dir;
  granlab::CalibrateOptions cal_opt;
  bool cal_no_plots = false;
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Fit the declared model to measured curves, trace the residual to an effect, refit, report the error before and after");
  calibrate->add_option("calibration", calibration_file, "Calibration file (JSON; format in app/config/calibrate_config.hpp, examples/)")
      ->required()
      ->check(CLI::ExistingFile);
  calibrate->add_option("-o,--output", calibration_dir, "Output folder: calibration.json, report.html, plots/, runs/ (the cache)")->required();
  calibrate->add_option("-j,--jobs", cal_opt.jobs, "Runs at a time (default: one per core)")->check(CLI::PositiveNumber);
  calibrate->add_option("-t,--threads", cal_opt.threads, "Cores to use in all (default: all; under mpirun: per rank)")->check(CLI::PositiveNumber);
  calibrate->add_flag("--no-plots", cal_no_plots, "Skip the gnuplot pictures");
  calibrate->add_flag("--check", check_only, check_help);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a missing file or a bad option is bad input: 2
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (mpi && !run->parsed() && !calibrate->parsed())
      throw granlab::ConfigError("mpirun", "only granlab run and granlab calibrate spread over MPI ranks");
    if (calibrate->parsed()) {
      if (mpi && check_only) throw granlab::ConfigError("--check", "not under mpirun (run it alone)");
      if (mpi && granlab::mpi_rank() != 0) {
        // a worker: runs the evaluations rank 0 hands out until the calibration is done
        granlab::CampaignOptions worker;
        worker.threads = cal_opt.threads;
        return granlab::mpi_serve(worker);
      }
      granlab::check_output_folder(calibration_dir, {calibration_file});
      if (check_only) {
        const granlab::CalibrationDef d = granlab::read_calibration(calibration_file);
        for (const std::string& n : d.data_notes) std::fprintf(stderr, "granlab calibrate: %s\n", n.c_str());
        std::fprintf(stderr, "granlab calibrate: %zu train and %zu validate test(s), %zu declared parameter(s), %zu candidate effect(s): valid\n",
                     d.train.size(), d.validate.size(), d.declared.size(), d.effects.size());
        return 0;
      }
      cal_opt.plots = !cal_no_plots;
      if (!mpi) return granlab::run_calibration(calibration_file, calibration_dir, cal_opt);
      cal_opt.runner = granlab::mpi_dispatch;
      return granlab::mpi_release_workers(granlab::run_calibration(calibration_file, calibration_dir, cal_opt));
    }
    if (run->parsed()) {
      if (mpi && granlab::mpi_rank() != 0) {
        // a worker: runs what rank 0 hands out. Rank 0 alone reads and checks the campaign
        // and its folder, so that no worker looks at the folder while rank 0 is opening it
        // (nor repeats rank 0's errors)
        granlab::CampaignOptions worker;
        worker.threads = threads;
        return granlab::mpi_serve(worker);
      }
      granlab::check_output_folder(campaign_dir, {campaign_file});
      const granlab::Json campaign = granlab::read_json_file(campaign_file);
      auto runs = granlab::expand_campaign(campaign);
      if (!only.empty()) {
        if (slurm || task >= 0) throw granlab::ConfigError("--only", slurm ? "not with --slurm (the array runs every run)" : "not with --task (it names one run already)");
        runs = granlab::runs_matching(runs, only);
      }
      if (mpi && (check_only || slurm || task >= 0))
        throw granlab::ConfigError(check_only ? "--check" : slurm ? "--slurm" : "--task", "not under mpirun (run it alone)");
      if (check_only) {
        std::fprintf(stderr, "granlab run: %zu run(s), valid:", runs.size());
        for (const auto& r : runs) std::fprintf(stderr, " %s", r.name.c_str());
        std::fputc('\n', stderr);
        return 0;
      }
      if (slurm) {
        if (task >= 0) throw granlab::ConfigError("--task", "an array task is started by the array (--slurm writes it)");
        const granlab::SlurmArray a = granlab::write_slurm_array(
            campaign_file, campaign_dir, runs.size(), cpus_per_task,
            "granlab-" + std::filesystem::path(campaign_file).stem().string(), granlab::this_executable());
        std::string command;
        for (const std::string& w : a.sbatch) command += (command.empty() ? "" : " ") + granlab::shell_quoted(w);
        std::fprintf(stderr, "granlab run: %zu array task(s) in %s\n", runs.size(), a.script.c_str());
        if (!submit) {
          std::printf("%s\n", command.c_str());
          return 0;
        }
        const int rc = granlab::submit_slurm_array(a);
        if (rc == 127) throw std::runtime_error("sbatch not found: submit by hand with: " + command);
        return rc == 0 ? 0 : 1;
      }
      granlab::CampaignOptions opt;
      opt.task = task;
      opt.jobs = jobs;
      opt.threads = threads;
      opt.force = force;
      opt.timers = timers;
      opt.progress = !quiet && isatty(STDERR_FILENO);
      if (mpi) return granlab::run_campaign_over_mpi(runs, campaign, campaign_dir, opt);
      return granlab::run_campaign(runs, campaign, campaign_dir, opt);
    }
    if (shape->parsed()) {
      if (shape_file.empty() == want_psi->empty())
        throw granlab::ConfigError("granlab shape", "give either a template file or --sphericity and --angularity");
      const granlab::Json report = shape_file.empty()
                                       ? granlab::shape_search_report(target_sphericity, target_angularity)
                                       : granlab::shape_report_for_file(shape_file);
      std::cout << report.dump(2) << '\n';
    }
    if (band->parsed()) {
      granlab::check_output_folder(band_dir, {band_source});
      band_opt.plots = !no_plots;
      band_opt.height_profile_removed = !plain_search;
      const granlab::Json j = granlab::run_band_analysis(band_source, band_dir, band_opt);
      const granlab::Json& b = j["band"];
      const granlab::Json& x13 = j["views"]["X1-X3"];
      if (b.is_null() && x13["status"] == "weak")
        std::fprintf(stderr, "granlab band: no band at the confidence bar; a weak band in X1-X3 at %.1f deg (confidence %.3f, z %.0f) -> %s\n",
                     x13["inclination_deg"].get<double>(), x13["confidence"].get<double>(), x13["z"].get<double>(),
                     band_dir.c_str());
      else if (b.is_null())
        std::fprintf(stderr, "granlab band: no band found (pattern %s) -> %s\n", j["pattern"].get<std::string>().c_str(),
                     band_dir.c_str());
      else
        std::fprintf(stderr, "granlab band: %s band at %.1f deg, slab %.1f d50, FWHM %.1f d50, confidence %.2f, pattern %s -> %s\n",
                     b["from"].get<std::string>().c_str(), b["inclination_deg"].get<double>(),
                     b["thickness_d50"].get<double>(), b["width_fwhm_d50"].is_number() ? b["width_fwhm_d50"].get<double>() : 0.0,
                     b["confidence"].get<double>(),
                     j["pattern"].get<std::string>().c_str(), band_dir.c_str());
    }
    if (report->parsed()) {
      report_opt.plots = !report_no_plots;
      const int n = granlab::write_report(report_dir, report_opt);
      std::fprintf(stderr, "granlab report: %d run(s) -> %s/report.html\n", n, report_dir.c_str());
    }
    if (study->parsed()) {
      granlab::StudyOptions o;
      o.plots = !study_no_plots;
      const int n = granlab::write_seed_study(study_dirs, study_out, o);
      std::fprintf(stderr, "granlab study: %d conclusion(s) judged -> %s/SEED_STUDY.md\n", n, study_out.c_str());
    }
    if (sim->parsed()) {
      granlab::check_output_folder(out_dir, {scene});
      if (check_only) {
        granlab::SceneRun sr;
        const auto w = granlab::build_scene(granlab::read_json_file(scene), sr);
        std::fprintf(stderr, "granlab simulate: %d bodies, %d sub-spheres, %ld steps of %.6g s: valid\n", w->body_count(),
                     w->sub_count(), sr.steps, w->settings.dt);
        return 0;
      }
      const granlab::SimulateReport r = granlab::simulate_scene(scene, out_dir);
      std::fprintf(stderr, "granlab simulate: %ld bodies, %ld sub-spheres, %ld steps of %.6g s in %.2f s -> %s\n",
                   r.bodies, r.sub_spheres, r.steps, r.dt, r.wall_seconds, out_dir.c_str());
    }
  } catch (const granlab::ConfigError& e) {
    if (granlab::mpi_rank() == 0) std::cerr << "granlab: bad input: " << (e.path.empty() ? std::string("/") : "") << e.what() << '\n';
    granlab::abort_mpi(2);
    return 2;
  } catch (const granlab::DataError& e) {
    if (granlab::mpi_rank() == 0) std::cerr << "granlab: bad data: " << e.what() << '\n';
    granlab::abort_mpi(2);
    return 2;
  } catch (const granlab::InstabilityError& e) {
    std::cerr << "granlab: the run went unstable: " << e.what() << '\n';
    granlab::abort_mpi(3);
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "granlab: " << e.what() << '\n';
    granlab::abort_mpi(1);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // under mpirun / srun with several ranks, MPI first (it may take its own arguments)
  const bool mpi = granlab::started_under_mpi(argc, argv);
  const int status = granlab_main(argc, argv, mpi);
  granlab::finish_mpi();
  return status;
}
