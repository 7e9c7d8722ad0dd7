#include "hdf5_output.hpp"

#include "local_measures.hpp"
#include "micro_measures.hpp"
#include "stress.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace granlab {

namespace {

void check(herr_t status, const char* what) {
  if (status < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
}

void write_string_attr(hid_t obj, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, type, value.c_str()), name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

void write_double_attr(hid_t obj, const char* name, double value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), name);
  H5Aclose(attr);
  H5Sclose(space);
}

template <class T>
void write_dataset(hid_t loc, const char* name, hid_t type, const T* data, hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  const hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  const hid_t set = H5Dcreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set < 0) throw std::runtime_error(std::string("HDF5: cannot create ") + name);
  if (rows * cols > 0) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  H5Dclose(set);
  H5Sclose(space);
}

}  // namespace

ResultsFile::ResultsFile(const std::string& path, const std::string& config_json, const std::string& version,
                         const std::string& spool)
    : path_(path), config_(config_json), version_(version), spool_(spool) {
  std::filesystem::create_directories(spool_);
}

ResultsFile::~ResultsFile() {
  if (file_ >= 0) H5Fclose(file_);
}

void ResultsFile::close() {
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
  // the spool's files, then the folder: only what this file wrote (a folder holding
  // anything else stays, and says so)
  for (size_t k = 0; k < frames_.size(); ++k) std::filesystem::remove(spool_file(k));
  std::filesystem::remove(std::filesystem::path(spool_) / "bodies.h5");
  std::filesystem::remove(spool_);
}

std::string ResultsFile::spool_file(size_t frame) const {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.h5", frame);
  return (std::filesystem::path(spool_) / name).string();
}

void ResultsFile::keep_frames(const std::vector<Frame>& frames, bool bodies) {
  frames_ = frames;
  bodies_ = bodies;
  for (size_t k = frames.size();; ++k) {
    if (!std::filesystem::exists(spool_file(k))) break;
    std::filesystem::remove(spool_file(k));
  }
  if (!bodies) std::filesystem::remove(std::filesystem::path(spool_) / "bodies.h5");
}

void ResultsFile::write_frame(const World& w) {
  char name[64];
  std::snprintf(name, sizeof name, "/frames/%06zu", frames_.size());
  const hid_t file = H5Fcreate(spool_file(frames_.size()).c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot create " + spool_file(frames_.size()));
  H5Gclose(H5Gcreate2(file, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const hid_t g = H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  write_double_attr(g, "step", double(w.step_count));
  write_double_attr(g, "time", w.time);
  const int n = w.body_count();
  std::vector<double> buf(size_t(n) * 4);
  auto put3 = [&](const char* set, const std::vector<Vec3>& v) {
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) buf[size_t(i) * 3 + k] = v[i][k];
    write_dataset(g, set, H5T_NATIVE_DOUBLE, buf.data(), n, 3);
  };
  put3("position", w.position);
  put3("rotation", w.rotation_accum);
  put3("velocity", w.velocity);
  put3("angular_velocity", w.ang_velocity);
  for (int i = 0; i < n; ++i) {
    const Quat& q = w.orientation[i];
    buf[size_t(i) * 4 + 0] = q.w(), buf[size_t(i) * 4 + 1] = q.x();
    buf[size_t(i) * 4 + 2] = q.y(), buf[size_t(i) * 4 + 3] = q.z();
  }
  write_dataset(g, "orientation", H5T_NATIVE_DOUBLE, buf.data(), n, 4);
  for (int i = 0; i < n; ++i) buf[i] = w.templates[w.body_template[i]].equivalent_diameter;
  write_dataset(g, "diameter", H5T_NATIVE_DOUBLE, buf.data(), n, 1);
  write_dataset(g, "friction_dissipated", H5T_NATIVE_DOUBLE, w.friction_dissipated.data(), n, 1);
  const std::vector<int> contacts = particle_contact_numbers(w);
  write_dataset(g, "contacts", H5T_NATIVE_INT, contacts.data(), n, 1);
  const std::vector<double> e = local_void_ratios(w);
  write_dataset(g, "local_void_ratio", H5T_NATIVE_DOUBLE, e.data(), n, 1);
  const ParticleStress ps = particle_stresses(w);
  std::vector<double> sig(size_t(n) * 9);
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) sig[size_t(i) * 9 + 3 * r + c] = ps.sigma[i](r, c);
  write_dataset(g, "particle_stress", H5T_NATIVE_DOUBLE, sig.data(), n, 9);
  H5Gclose(g);
  check(H5Fclose(file), "closing a frame");
  frames_.push_back({name, w.time, n});
}

void ResultsFile::write_shear_start(const World& w) {
  const std::string spooled = (std::filesystem::path(spool_) / "bodies.h5").string();
  const hid_t file = H5Fcreate(spooled.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot create " + spooled);
  const hid_t g = H5Gcreate2(file, "bodies", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const size_t n = w.position.size();
  std::vector<double> buf(n * 3);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) buf[i * 3 + k] = w.position[i][k];
  write_dataset(g, "initial_position", H5T_NATIVE_DOUBLE, buf.data(), n, 3);
  write_dataset(g, "initial_friction_dissipated", H5T_NATIVE_DOUBLE, w.friction_dissipated.data(), n, 1);
  write_dataset(g, "template", H5T_NATIVE_INT, w.body_template.data(), n, 1);
  H5Gclose(g);
  check(H5Fclose(file), "closing bodies");
  bodies_ = true;
}

void ResultsFile::write_macro(const std::vector<std::string>& names,
                              const std::vector<std::vector<double>>& rows, const std::vector<int>& stage) {
  file_ = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("cannot create " + path_);
  write_string_attr(file_, "program", "granlab");
  write_string_attr(file_, "version", version_);
  write_string_attr(file_, "config", config_);
  H5Gclose(H5Gcreate2(file_, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  auto copy = [&](const std::string& from, const std::string& object) {
    const hid_t src = H5Fopen(from.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (src < 0) throw std::runtime_error("cannot read " + from);
    check(H5Ocopy(src, object.c_str(), file_, object.c_str(), H5P_DEFAULT, H5P_DEFAULT), object.c_str());
    H5Fclose(src);
  };
  for (size_t k = 0; k < frames_.size(); ++k) copy(spool_file(k), frames_[k].group);
  if (bodies_) copy((std::filesystem::path(spool_) / "bodies.h5").string(), "/bodies");
  const hid_t g = H5Gcreate2(file_, "macro", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<double> col(rows.size());
  for (size_t c = 0; c < names.size(); ++c) {
    for (size_t r = 0; r < rows.size(); ++r) col[r] = rows[r][c];
    write_dataset(g, names[c].c_str(), H5T_NATIVE_DOUBLE, col.data(), rows.size(), 1);
  }
  write_dataset(g, "stage", H5T_NATIVE_INT, stage.data(), stage.size(), 1);
  H5Gclose(g);
}

void ResultsFile::write_xdmf(const std::string& xmf_path, const std::string& h5) const {
  std::ofstream x(xmf_path);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Frame& f : frames_) {
    x << "   <Grid Name=\"" << f.group << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << f.time << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.n << "\"/>\n"
      << "    <Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"" << f.n
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << f.group
      << "/position</DataItem></Geometry>\n";
    for (const char* v : {"rotation", "velocity", "angular_velocity"})
      x << "    <Attribute Name=\"" << v << "\" AttributeType=\"Vector\" Center=\"Node\"><DataItem Dimensions=\""
        << f.n << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << f.group << "/" << v
        << "</DataItem></Attribute>\n";
    x << "    <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\""
      << f.n << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << f.group
      << "/diameter</DataItem></Attribute>\n   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
}

}  // namespace granlab
