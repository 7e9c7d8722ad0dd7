// app/output_folder.cpp -- see output_folder.hpp.
#include "output_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>

namespace granlab {

namespace {

// `a` is `b` or a folder above it (both absolute and normal)
bool is_same_or_above(const fs::path& a, const fs::path& b) {
  auto ia = a.begin(), ib = b.begin();
  for (; ia != a.end(); ++ia, ++ib)
    if (ib == b.end() || *ia != *ib) return false;
  return true;
}

fs::path with_suffix(const fs::path& dir, const char* suffix) { return fs::path(dir.string() + suffix); }

void write_marker_file(const fs::path& file, const std::string& kind) {
  std::ofstream m(file);
  m << Json{{"written_by", "granlab"}, {"kind", kind}, {"version", GRANLAB_VERSION}}.dump() << '\n';
  if (!m) throw std::runtime_error("cannot write " + file.string());
}

void write_marker(const fs::path& dir, const std::string& kind) { write_marker_file(dir / kMarkerFile, kind); }

// Removes a folder granlab wrote; refuses anything else.
void remove_own(const fs::path& dir) {
  if (!fs::exists(fs::symlink_status(dir))) return;
  if (fs::is_symlink(fs::symlink_status(dir)) || !fs::is_directory(dir) || !written_by_granlab(dir))
    throw std::runtime_error(dir.string() + " was not written by granlab: left as it is (move it away or name another output)");
  fs::remove_all(dir);
}

}  // namespace

fs::path output_path(const std::string& requested) {
  fs::path p = fs::absolute(fs::path(requested)).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();  // "prev/" is "prev"
  if (!p.has_filename() || p == p.root_path()) return p;
  return fs::weakly_canonical(p.parent_path()) / p.filename();
}

bool written_by_granlab(const fs::path& dir) {
  std::ifstream in(dir / kMarkerFile);
  if (!in) return false;
  try {
    const Json j = Json::parse(in);
    return j.is_object() && j.value("written_by", "") == "granlab";
  } catch (...) {
    return false;
  }
}

fs::path check_output_folder(const std::string& requested, const std::vector<std::string>& inputs,
                             const std::string& option) {
  if (requested.empty()) throw ConfigError(option, "expected a folder name, found an empty one");
  const fs::path dir = output_path(requested);
  const std::string name = dir.filename().string();
  if (name.empty() || name == "." || name == ".." || dir == dir.root_path())
    throw ConfigError(option, "\"" + requested + "\" is not a folder granlab may write into: name a new folder");
  const fs::path here = fs::weakly_canonical(fs::current_path());
  if (is_same_or_above(dir, here))
    throw ConfigError(option, "\"" + requested + "\" is the current folder or above it: name a new folder");
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    const fs::path src = fs::weakly_canonical(fs::absolute(in));
    if (is_same_or_above(dir, src))
      throw ConfigError(option, "\"" + requested + "\" is or holds the input " + in + ": name another folder");
  }
  const fs::file_status st = fs::symlink_status(dir);
  if (fs::exists(st)) {
    if (fs::is_symlink(st)) throw ConfigError(option, "\"" + requested + "\" is a symbolic link: name a folder");
    if (!fs::is_directory(st)) throw ConfigError(option, "\"" + requested + "\" is an existing file, not a folder");
    if (!fs::is_empty(dir) && !written_by_granlab(dir))
      throw ConfigError(option, "\"" + requested + "\" holds files granlab did not write (no " + kMarkerFile +
                                    " marker): name a new folder, or empty it yourself");
  }
  return dir;
}

fs::path begin_output(const fs::path& dir, const std::string& kind) {
  const fs::path partial = with_suffix(dir, ".partial");
  remove_own(partial);
  fs::create_directories(partial);
  write_marker(partial, kind);
  return partial;
}

void commit_output(const fs::path& partial, const fs::path& dir) {
  if (fs::exists(fs::symlink_status(dir)) && fs::is_directory(dir) && fs::is_empty(dir)) fs::remove(dir);
  remove_own(dir);
  fs::rename(partial, dir);
}

void fail_output(const fs::path& partial, const fs::path& dir) {
  const fs::path failed = with_suffix(dir, ".failed");
  remove_own(failed);
  fs::rename(partial, failed);
}

void open_collection_folder(const fs::path& dir, const std::string& kind, const std::string& option) {
  if (fs::exists(fs::symlink_status(dir))) {
    if (!fs::is_directory(fs::symlink_status(dir)))
      throw ConfigError(option, dir.string() + " exists and is not a folder");
    // emptiness first, then the marker: a marker renamed in between is read whole
    if (!fs::is_empty(dir)) {
      if (written_by_granlab(dir)) return;
      throw ConfigError(option, dir.string() + " holds files granlab did not write (no " + std::string(kMarkerFile) +
                                    " marker): name a new folder, or empty it yourself");
    }
  }
  // the marker written beside the folder and renamed into it: whoever looks at DIR
  // meanwhile (the workers of an mpirun, an array's tasks) finds no folder, an empty one
  // or one with its whole marker, never a half-written marker that reads as a user's
  // folder (rename(2) of a file is atomic)
  fs::path target = fs::absolute(dir).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // named with a trailing slash
  fs::create_directories(target);
  if (written_by_granlab(target)) return;  // another runner marked it meanwhile
  std::random_device entropy;  // a name of its own per process and thread, on any node of a shared disk
  std::string name = target.filename().string();
  name.insert(0, 1, '.');
  name += ".granlab-" + std::to_string(entropy()) + std::to_string(entropy());
  const fs::path fresh = target.parent_path() / name;
  try {
    write_marker_file(fresh, kind);
    fs::rename(fresh, target / kMarkerFile);
  } catch (...) {
    std::error_code ignored;
    fs::remove(fresh, ignored);
    throw;
  }
}

FolderLock::FolderLock(const fs::path& dir, Mode mode, const std::string& name) {
  const fs::path file = dir / name;
  fd_ = open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + file.string());
  if (flock(fd_, (mode == Mode::shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
    char buf[32] = {};
    const ssize_t n = pread(fd_, buf, sizeof buf - 1, 0);
    close(fd_);
    throw std::runtime_error(dir.string() + " is in use by another granlab" +
                             (n > 0 ? " (pid " + std::string(buf, static_cast<size_t>(n)) + ")" : std::string()) +
                             ": wait for it to finish or stop it");
  }
  const std::string pid = std::to_string(getpid());
  if (mode == Mode::shared) return;  // the pid of one holder among several would mislead
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // the pid is only a courtesy to the next runner's message
  }
}

FolderLock::~FolderLock() { close(fd_); }

namespace {

constexpr uint64_t kFnvBasis = 14695981039346656037ull, kFnvPrime = 1099511628211ull;  // FNV-1a 64

void fnv_add(uint64_t& h, const char* data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= kFnvPrime;
  }
}

std::string hex16(uint64_t h) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

}  // namespace

std::string file_hash(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  uint64_t h = kFnvBasis;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    fnv_add(h, buf, static_cast<size_t>(in.gcount()));
  }
  return hex16(h);
}

std::string text_hash(const std::string& text) {
  uint64_t h = kFnvBasis;
  fnv_add(h, text.data(), text.size());
  return hex16(h);
}

namespace {

std::map<std::string, fs::path> manifest_files(const fs::path& dir) {
  std::map<std::string, fs::path> files;  // sorted: the manifest's bytes do not depend on the listing order
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).generic_string();
    if (rel == kManifestFile || rel == kMarkerFile) continue;
    files[rel] = e.path();
  }
  return files;
}

}  // namespace

void write_manifest(const fs::path& dir) {
  Json files = Json::object();
  for (const auto& [rel, path] : manifest_files(dir))
    files[rel] = {{"bytes", fs::file_size(path)}, {"fnv1a64", file_hash(path)}};
  const fs::path tmp = dir / (std::string(kManifestFile) + ".tmp");
  {
    std::ofstream m(tmp);
    m << Json{{"files", files}}.dump(2) << '\n';
    if (!m) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, dir / kManifestFile);
}

std::string check_manifest(const fs::path& dir) {
  Json m;
  try {
    std::ifstream in(dir / kManifestFile);
    if (!in) return "no manifest";
    m = Json::parse(in);
    if (!m.is_object() || !m.contains("files") || !m["files"].is_object()) return "the manifest is damaged";
  } catch (...) {
    return "the manifest is damaged";
  }
  try {
    for (const auto& [rel, entry] : m["files"].items()) {
      const fs::path f = dir / rel;
      if (!fs::is_regular_file(f)) return rel + " is missing";
      if (!entry.is_object() || fs::file_size(f) != entry.value("bytes", uint64_t{0}) ||
          file_hash(f) != entry.value("fnv1a64", std::string()))
        return rel + " has changed";
    }
  } catch (const std::exception& e) {
    return std::string("cannot check the manifest: ") + e.what();
  }
  return {};
}

}  // namespace granlab
