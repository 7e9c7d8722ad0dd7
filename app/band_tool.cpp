// app/band_tool.cpp -- see band_tool.hpp.
#include "band_tool.hpp"

#include "../analysis/band.hpp"
#include "../analysis/band_source.hpp"
#include "../analysis/local_measures.hpp"
#include "../analysis/micro_measures.hpp"
#include "gnuplot.hpp"
#include "output_folder.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace granlab {
namespace fs = std::filesystem;

namespace {

Json band_json(const Band& b) {
  return {{"detected", b.detected},
          {"status", b.status()},
          {"inclination_deg", b.inclination_deg},
          {"direction_deg", b.direction_deg},
          {"inclination_range_deg", b.has_range ? Json::array({b.inclination_range[0], b.inclination_range[1]}) : Json(nullptr)},
          {"thickness_d50", b.thickness_d50},
          {"width_fwhm_d50", b.width > 0 ? Json(b.width_d50) : Json(nullptr)},
          {"confidence", b.confidence},
          {"rotation_ratio", b.rotation_ratio},
          {"z", b.z},
          {"eta2", b.eta2},
          {"null_eta2", b.null_eta2},
          {"particles_inside", b.inside},
          {"normal", {b.normal.x(), b.normal.y(), b.normal.z()}},
          {"offset_m", b.offset}};
}

// Thornton's mechanical coordination number of the particles inside (or outside) the band
Json subset_zm(const std::vector<double>& contacts, const std::vector<char>& inside, bool which) {
  std::vector<double> subset;
  for (size_t i = 0; i < contacts.size(); ++i)
    if (static_cast<bool>(inside[i]) == which) subset.push_back(contacts[i]);
  const std::optional<double> zm = mechanical_coordination(subset);
  return zm ? Json(*zm) : Json(nullptr);
}

// mean inside, mean outside and their ratio of one per-particle quantity
Json contrast(const std::vector<double>& v, const std::vector<char>& inside) {
  double si = 0, so = 0;
  long ni = 0, no = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) continue;
    (inside[i] ? si : so) += v[i];
    ++(inside[i] ? ni : no);
  }
  if (ni == 0 || no == 0) return nullptr;
  const double mi = si / ni, mo = so / no;
  return {{"inside", mi}, {"outside", mo}, {"ratio", mo != 0 ? Json(mi / mo) : Json(nullptr)}};
}

// The two edges and the mid-line of a band in a view, as gnuplot line segments clipped
// to the square |h|, |v| <= reach around the centre (view coordinates in d50).
void write_band_lines(std::ofstream& out, const Band& b, const ViewBands& v, const Vec3& centre, double d50,
                      double reach) {
  const double nh = b.normal[v.horizontal], nv = b.normal[v.vertical];
  const double th = nv, tv = -nh;  // along the line
  for (double edge : {-0.5, 0.0, 0.5}) {
    // n . x = offset + edge h, in view coordinates relative to the centre, in d50
    const double rho = (b.offset + edge * b.thickness - b.normal.dot(centre)) / d50;
    const double ph = rho * nh, pv = rho * nv;
    double t0 = -1e30, t1 = 1e30;  // the part of p + t (th, tv) inside the square
    for (const auto& [p, t] : {std::pair{ph, th}, std::pair{pv, tv}}) {
      if (std::abs(t) < 1e-12) {
        if (std::abs(p) > reach) t0 = 1, t1 = 0;
        continue;
      }
      const double a = (-reach - p) / t, c = (reach - p) / t;
      t0 = std::max(t0, std::min(a, c));
      t1 = std::min(t1, std::max(a, c));
    }
    if (t0 >= t1) continue;
    out << ph + t0 * th << ' ' << pv + t0 * tv << '\n' << ph + t1 * th << ' ' << pv + t1 * tv << "\n\n";
  }
}

void plot_rotation_map(const fs::path& dir, const BandSource& s, const ViewBands& v, const Vec3& centre, double d50,
                       const char* axis_names[3]) {
  const size_t n = s.field.position.size();
  std::vector<double> w(n);
  for (size_t i = 0; i < n; ++i) w[i] = std::abs(s.field.rotation[i][v.normal_axis]);
  std::vector<double> sorted = w;
  std::sort(sorted.begin(), sorted.end());
  const double p90 = sorted[static_cast<size_t>(0.9 * (n - 1))];
  const double p98 = std::max(sorted[static_cast<size_t>(0.98 * (n - 1))], 1e-300);
  const std::string stem = "rotation_" + v.name;
  std::ofstream dat(dir / (stem + ".dat"));
  dat << "# h/d50 v/d50 circle_radius/d50 |rotation about " << axis_names[v.normal_axis] << "| (rad) top10\n";
  double reach = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 x = (s.field.position[i] - centre) / d50;
    reach = std::max({reach, std::abs(x[v.horizontal]) + 1, std::abs(x[v.vertical]) + 1});
    // radius by the rotation (capped at the grain's own), at least a dot so that every
    // particle shows
    const double r = std::max(0.05, 0.5 * s.field.diameter[i] / d50 * std::min(1.0, w[i] / p98));
    dat << x[v.horizontal] << ' ' << x[v.vertical] << ' ' << r << ' ' << w[i] << ' ' << (w[i] >= p90) << '\n';
  }
  dat.close();  // complete on disk before gnuplot reads it
  std::ofstream lines(dir / (stem + "_band.dat"));
  std::string label = "no band found";
  if (v.best.significant) {
    write_band_lines(lines, v.best, v, centre, d50, reach);
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s %.1f deg (halves %.0f-%.0f) to %s, slab %.1f d50, FWHM %.1f d50, confidence %.3f (z %.0f), rotation %.1fx",
                  v.best.detected ? "band" : "weak band", v.best.inclination_deg, v.best.inclination_range[0],
                  v.best.inclination_range[1], axis_names[v.horizontal], v.best.thickness_d50, v.best.width_d50,
                  v.best.confidence, v.best.z,
                  v.best.rotation_ratio);
    label = buf;
    if (v.second.detected) {
      write_band_lines(lines, v.second, v, centre, d50, reach);
      std::snprintf(buf, sizeof buf, "; %s band %.1f deg", v.conjugate ? "conjugate" : "second", v.second.inclination_deg);
      label += buf;
    }
  } else {
    lines << "0 0\n";
  }
  lines.close();
  std::ofstream gp(dir / (stem + ".gp"));
  gp << "set terminal pngcairo size 800,800 noenhanced\n"
     << "set output '" << stem << ".png'\n"
     << "set size ratio -1\n"
     << "set title \"rotation about " << axis_names[v.normal_axis] << " (" << v.name << " view)\\n" << label << "\"\n"
     << "set xlabel '" << axis_names[v.horizontal] << " / d50'\nset ylabel '" << axis_names[v.vertical] << " / d50'\n"
     << "set style fill transparent solid 0.6 noborder\n"
     << "plot '" << stem << ".dat' using ($5 < 0.5 ? $1 : 1/0):2:3 with circles lc rgb '#7f7f7f' title 'particles', \\\n"
     << "     '' using ($5 > 0.5 ? $1 : 1/0):2:3 with circles lc rgb '#e7298a' title 'top 10 % rotation'";
  if (v.best.significant)
    gp << ", \\\n     '" << stem << "_band.dat' using 1:2 with lines lw 2 " << (v.best.detected ? "" : "dt 2 ")
       << "lc rgb '#1b9e77' title '" << (v.best.detected ? "fitted band" : "weak band (below the confidence or rotation bar)") << "'";
  gp << '\n';
  gp.close();
  run_gnuplot(dir, stem + ".gp");
}

void plot_displacement(const fs::path& dir, const BandSource& s, const Vec3& centre, double d50) {
  std::ofstream dat(dir / "displacement_X1-X3.dat");
  dat << "# X3/d50 X1/d50 u3/d50 u1/d50 (initial centroid and displacement)\n";
  for (size_t i = 0; i < s.field.position.size(); ++i) {
    const Vec3 x = (s.field.position[i] - centre) / d50, u = s.displacement[i] / d50;
    dat << x[2] << ' ' << x[0] << ' ' << u[2] << ' ' << u[0] << '\n';
  }
  dat.close();
  std::ofstream gp(dir / "displacement_X1-X3.gp");
  gp << "set terminal pngcairo size 800,800 noenhanced\n"
     << "set output 'displacement_X1-X3.png'\n"
     << "set size ratio -1\nset title 'particle displacement (X1-X3 view)'\n"
     << "set xlabel 'X3 / d50'\nset ylabel 'X1 / d50'\n"
     << "plot 'displacement_X1-X3.dat' using 1:2:3:4 with vectors head size 0.3,20 lc rgb '#1f78b4' notitle\n";
  gp.close();
  run_gnuplot(dir, "displacement_X1-X3.gp");
}

// phi_max and psi_max from a run's summary.json, when present
void theory_inputs(const fs::path& summary, double& phi, double& psi) {
  if (!fs::exists(summary)) return;
  const Json j = read_json_file(summary.string());
  if (std::isnan(phi) && j.contains("phi_max_deg") && j["phi_max_deg"].is_number()) phi = j["phi_max_deg"];
  if (std::isnan(psi) && j.contains("psi_max_deg") && j["psi_max_deg"].is_number()) psi = j["psi_max_deg"];
}

}  // namespace

Json run_band_analysis(const std::string& source, const std::string& out_dir, const BandToolOptions& opt) {
  double phi = opt.phi_deg, psi = opt.psi_deg;
  fs::path src(source);
  BandSource s;
  try {
    if (fs::is_directory(src)) {
      theory_inputs(src / "summary.json", phi, psi);
      s = read_band_source_h5((src / "results.h5").string(), opt.frame, opt.since);
    } else if (src.extension() == ".h5") {
      theory_inputs(src.parent_path() / "summary.json", phi, psi);
      s = read_band_source_h5(src.string(), opt.frame, opt.since);
    } else {
      s = read_band_source_csv(src.string());
    }
  } catch (const std::runtime_error& e) {
    throw ConfigError(source, e.what());  // a source that cannot be read is bad input
  }
  BandOptions bo;
  bo.remove_height_profile = opt.height_profile_removed;
  const BandReport rep = detect_bands(s.field, bo);
  const size_t n = s.field.position.size();

  Json j;
  j["source"] = s.origin;
  j["detector"] = kBandDetectorVersion;
  j["height_profile_removed"] = bo.remove_height_profile;
  j["particles"] = n;
  j["d50_m"] = rep.d50;
  j["axes"] = "X1 = x (sigma1, axial), X2 = y, X3 = z (sigma3); inclination to the view's horizontal axis";
  for (const ViewBands& v : rep.views) {
    Json jv = band_json(v.best);
    jv["second"] = v.second.detected ? band_json(v.second) : Json(nullptr);
    jv["conjugate"] = v.conjugate;
    j["views"][v.name] = jv;
  }
  j["pattern"] = rep.pattern;
  j["extent_d50"] = rep.extent_d50;
  j["pattern_testable"] = rep.pattern_testable;
  j["plane"] = band_json(rep.plane);
  const Band* chosen = rep.chosen();
  if (chosen) {
    j["band"] = band_json(*chosen);
    j["band"]["from"] = chosen == &rep.plane ? "plane" : "X1-X3";
  } else {
    j["band"] = nullptr;
  }
  Json theory = {{"phi_max_deg", std::isnan(phi) ? Json(nullptr) : Json(phi)},
                 {"psi_max_deg", std::isnan(psi) ? Json(nullptr) : Json(psi)}};
  if (!std::isnan(phi) && !std::isnan(psi)) {
    const TheoryAngles t = band_theory_angles(phi, psi);
    theory["mohr_coulomb_deg"] = t.mohr_coulomb;
    theory["roscoe_deg"] = t.roscoe;
    theory["arthur_deg"] = t.arthur;
  }
  j["theory"] = theory;

  // inside / outside the chosen band (seed 000)
  std::vector<char> inside(n, 0);
  if (chosen)
    for (size_t i = 0; i < n; ++i) inside[i] = chosen->contains(s.field.position[i]);
  std::vector<double> rot(n), d2;
  for (size_t i = 0; i < n; ++i) rot[i] = s.field.rotation[i].norm();
  if (!s.displacement.empty()) {
    std::vector<Vec3> x1(n);
    for (size_t i = 0; i < n; ++i) x1[i] = s.field.position[i] + s.displacement[i];
    d2 = nonaffine_d2min(s.field.position, x1, 2.5 * rep.d50);
  }
  if (chosen) {
    Json io;
    io["particles_inside"] = std::count(inside.begin(), inside.end(), 1);
    io["rotation_rad"] = contrast(rot, inside);
    if (!s.friction.empty()) io["friction_dissipation_J"] = contrast(s.friction, inside);
    if (!s.contacts.empty()) {
      io["contacts_per_particle"] = contrast(s.contacts, inside);
      const Json zi = subset_zm(s.contacts, inside, true), zo = subset_zm(s.contacts, inside, false);
      io["Zm"] = {{"inside", zi}, {"outside", zo},
                  {"ratio", zi.is_number() && zo.is_number() && zo.get<double>() != 0 ? Json(zi.get<double>() / zo.get<double>()) : Json(nullptr)}};
    }
    if (!s.antisymmetric_stress.empty()) io["antisymmetric_stress_Pa"] = contrast(s.antisymmetric_stress, inside);
    if (!s.void_ratio.empty()) io["local_void_ratio"] = contrast(s.void_ratio, inside);
    if (!d2.empty()) io["d2min_d50sq"] = contrast([&] {
      std::vector<double> v = d2;
      for (double& x : v) x /= rep.d50 * rep.d50;
      return v;
    }(), inside);
    // what the seeds measured, beside granlab's ratios: seed 000 (2D DEM direct shear,
    // nine tests, at the end of shearing: rotation 5-17x, dissipation 12-96x, coordination
    // 3-19 % lower inside), seed 002 (2D DEM biaxial: void ratio higher and coordination
    // lower inside, in words only)
    io["published"] = {{"rotation_ratio", {{"seed_000", {5, 17}}}},
                       {"friction_dissipation_ratio", {{"seed_000", {12, 96}}}},
                       {"contacts_ratio", {{"seed_000", {0.81, 0.97}}, {"seed_002", "lower inside"}}},
                       {"local_void_ratio", {{"seed_002", "higher inside"}}}};
    j["inside_outside"] = io;
  } else {
    j["inside_outside"] = nullptr;
  }

  const fs::path out = output_path(out_dir);
  const fs::path partial = begin_output(out, "band");
  {
    std::ofstream p(partial / "particles.csv");
    p << "x,y,z,rx,ry,rz,d,inside";
    if (!d2.empty()) p << ",d2min";
    if (!s.friction.empty()) p << ",friction";
    if (!s.contacts.empty()) p << ",contacts";
    if (!s.void_ratio.empty()) p << ",void_ratio";
    if (!s.antisymmetric_stress.empty()) p << ",antisym";
    p << '\n';
    p.precision(10);
    for (size_t i = 0; i < n; ++i) {
      const Vec3& x = s.field.position[i];
      const Vec3& r = s.field.rotation[i];
      p << x.x() << ',' << x.y() << ',' << x.z() << ',' << r.x() << ',' << r.y() << ',' << r.z() << ','
        << s.field.diameter[i] << ',' << int(inside[i]);
      if (!d2.empty()) p << ',' << d2[i];
      if (!s.friction.empty()) p << ',' << s.friction[i];
      if (!s.contacts.empty()) p << ',' << s.contacts[i];
      if (!s.void_ratio.empty()) p << ',' << s.void_ratio[i];
      if (!s.antisymmetric_stress.empty()) p << ',' << s.antisymmetric_stress[i];
      p << '\n';
    }
  }
  if (opt.plots) {
    Vec3 centre = Vec3::Zero();
    for (const Vec3& x : s.field.position) centre += x;
    centre /= static_cast<double>(n);
    const char* names[3] = {"X1", "X2", "X3"};
    for (const ViewBands& v : rep.views) plot_rotation_map(partial, s, v, centre, rep.d50, names);
    if (!s.displacement.empty()) plot_displacement(partial, s, centre, rep.d50);
  }
  std::ofstream(partial / "band.json") << j.dump(2) << '\n';
  commit_output(partial, out);
  return j;
}

}  // namespace granlab
