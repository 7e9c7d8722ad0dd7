// lab/checkpoint.hpp -- a run's state as bytes, for a checkpoint and its resume: the
// world (engine/world_state.cpp), the specimen's measures, and where the run is (the
// stage, its loop state, the summary so far). The records already written and the files
// are the caller's (app/run_folder.cpp). The bytes are this build's: a checkpoint from
// another build or of another run config is not resumed (the caller checks both).
#pragma once

#include "stages.hpp"

namespace granlab {

// Format of the bytes; raise it with any change of what is written.
inline constexpr uint32_t kCheckpointFormat = 9;  // 9: the summary keeps the start's wave transit strain; 8: a membrane on the sigma2 faces; 7: the summary keeps a preparation's e range; 6: a contact load takes 64 bytes

// The state at a pause point: `next_step` is the stage's next step.
void save_run_state(StateWriter& out, const Bench& b, long next_step);

}  // namespace granlab
