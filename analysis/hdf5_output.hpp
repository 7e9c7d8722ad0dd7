// analysis/hdf5_output.hpp -- results.h5, the record of a laboratory run, and the XDMF
// file beside it that lets ParaView open its particle frames.
//
// Layout:
//   /            attributes: program ("granlab"), version, config (the run's JSON)
//   /macro/NAME  one 1-D double dataset per macro column (analysis/macro.hpp), plus
//                /macro/stage (int: index of the stage in the config)
//   /frames/NNNNNN/  step, time (attributes); datasets position (N x 3, m),
//                orientation (N x 4, w x y z), rotation (N x 3, accumulated rotation
//                vector, rad), velocity (N x 3, m/s), angular_velocity (N x 3, rad/s),
//                diameter (N, equivalent diameter, m), friction_dissipated (N, J, each
//                particle's share of the slip dissipation since the run began),
//                contacts (N, int: particles touched, analysis/micro_measures.hpp),
//                local_void_ratio (N, radical Voronoi cells, analysis/local_measures.hpp),
//                particle_stress (N x 9, Pa, row-major Love-Weber particle stress with
//                its antisymmetric part, analysis/stress.hpp)
//   /bodies/     at the start of shearing: initial_position (N x 3),
//                initial_friction_dissipated (N, J), template (N, int)
// While the run goes on, each frame (and /bodies) is a small file of its own in a spool
// folder (SPOOL/NNNNNN.h5, SPOOL/bodies.h5), complete once written; write_macro, at the
// end, writes results.h5 whole: the attributes, the frames and bodies copied from the
// spool (H5Ocopy: the same datasets), and /macro. So results.h5 is never half written, and
// a run resumed from a checkpoint keeps the frames written before it (keep_frames).
#pragma once

#include "../engine/world.hpp"

#include <string>
#include <vector>

namespace granlab {

class ResultsFile {
 public:
  struct Frame {
    std::string group;
    double time;
    long n;
  };
  // `spool`: the folder of the frames until the end (made if absent).
  ResultsFile(const std::string& path, const std::string& config_json, const std::string& version,
              const std::string& spool);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  void write_frame(const World& w);
  // /bodies at the start of shearing: reference positions and dissipation
  void write_shear_start(const World& w);
  // Writes results.h5 whole (the spooled frames and bodies, and the macro records).
  // columns: name -> values, all of one length; stage: per-row stage index
  void write_macro(const std::vector<std::string>& names, const std::vector<std::vector<double>>& rows,
                   const std::vector<int>& stage);
  // The frames written so far, and a resume's: the first `frames` kept, the spool's
  // later files (and bodies.h5 unless `bodies`) removed.
  const std::vector<Frame>& frames() const { return frames_; }
  bool bodies_written() const { return bodies_; }
  void keep_frames(const std::vector<Frame>& frames, bool bodies);
  // The XDMF index of the frames (beside the .h5; ParaView opens it).
  void write_xdmf(const std::string& xmf_path, const std::string& h5_name) const;
  // Closes results.h5 and removes the spool.
  void close();

 private:
  std::string path_, config_, version_, spool_;
  long file_ = -1;  // hid_t
  std::vector<Frame> frames_;
  bool bodies_ = false;
  std::string spool_file(size_t frame) const;
};

}  // namespace granlab
