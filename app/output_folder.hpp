// app/output_folder.hpp -- the folders granlab writes, and the rule that keeps a
// user's own files safe: granlab replaces or deletes only a folder it wrote itself.
//
// Every folder granlab writes (a run, a scene, a band analysis, a campaign) carries a
// marker file, `.granlab`, written first. A folder is replaced, or a stale DIR.partial
// or DIR.failed cleared, only when it carries that marker. Output goes to DIR.partial
// and is renamed to DIR when complete, so an interrupted command leaves an earlier DIR
// as it was.
//
// A run folder is complete when its manifest (`manifest.json`, written last: the size and
// FNV-1a 64 hash of every other file) matches its files; a campaign redoes a run whose
// files no longer match (app/campaign.hpp).
#pragma once

#include "config/json_reader.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace granlab {

namespace fs = std::filesystem;

inline constexpr const char* kMarkerFile = ".granlab";
inline constexpr const char* kManifestFile = "manifest.json";

// The absolute, normalised form of a requested output path: a trailing slash dropped,
// "." and ".." resolved, symbolic links above the last component resolved.
fs::path output_path(const std::string& requested);

// Whether `dir` carries granlab's marker.
bool written_by_granlab(const fs::path& dir);

// Checks, before anything is written, that `requested` may receive granlab's output.
// Refused (ConfigError naming `option`): an empty name; ".", "..", the root, the current
// folder or a folder above it; a folder that holds any of `inputs`; an existing file; an
// existing folder with files in it that granlab did not write (no marker). Returns
// output_path(requested).
fs::path check_output_folder(const std::string& requested, const std::vector<std::string>& inputs,
                             const std::string& option = "-o");

// Creates DIR.partial with its marker (`kind`: "run", "scene", "band", ...), replacing
// a stale DIR.partial only when granlab wrote it. Returns DIR.partial.
fs::path begin_output(const fs::path& dir, const std::string& kind);

// Moves a complete DIR.partial to DIR, replacing an earlier DIR only when granlab wrote it
// (otherwise std::runtime_error, and DIR.partial stays).
void commit_output(const fs::path& partial, const fs::path& dir);

// Moves DIR.partial to DIR.failed (replacing an earlier DIR.failed that granlab wrote).
void fail_output(const fs::path& partial, const fs::path& dir);

// Creates a folder that collects granlab's folders (a campaign's, a report's plots)
// when absent, with its marker; an existing folder is accepted when granlab wrote it or
// when it is empty. ConfigError (naming `option`) otherwise. Its marker appears whole
// (written beside the folder, renamed into it), so that runners started beside each
// other (MPI ranks, array tasks) can open and check it at once.
void open_collection_folder(const fs::path& dir, const std::string& kind, const std::string& option = "-o");

// Holds an exclusive lock on DIR/.granlab.lock for its life (processes forked meanwhile
// inherit it), so that two granlab commands never write one folder. A second one gets
// std::runtime_error naming the holder's pid. A shared lock (the tasks of a Slurm
// array, each writing one run of DIR) admits other shared holders and no exclusive one;
// `file` names another lock file in DIR (a task's lock on its run).
class FolderLock {
 public:
  enum class Mode { exclusive, shared };
  explicit FolderLock(const fs::path& dir, Mode mode = Mode::exclusive, const std::string& file = ".granlab.lock");
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// FNV-1a 64 of a file's bytes, or of a string, as 16 hex digits.
std::string file_hash(const fs::path& file);
std::string text_hash(const std::string& text);

// Writes DIR/manifest.json: every regular file below DIR (the manifest and marker aside)
// with its size in bytes and its hash. Call last, when nothing else is written.
void write_manifest(const fs::path& dir);

// Empty when DIR's files match its manifest; otherwise what does not match
// ("no manifest", "results.h5 changed", "macro.csv missing", ...).
std::string check_manifest(const fs::path& dir);

}  // namespace granlab
