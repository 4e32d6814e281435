// Foxglove's scene topics in a recording, so that Foxglove's 3D panel shows the run:
//   tf     foxglove::FrameTransforms: every URDF link's pose in "world", at 100 Hz
//   scene  foxglove::SceneUpdate: once, the terrain boxes (entity "terrain", frame world) and
//          each link's box/cylinder/sphere visuals in its own frame (frame_locked, so they
//          follow tf); then at 100 Hz the entity "contacts": the detected contact points and
//          one arrow per end-effector force (1 m per 1000 N).
// Computed on the recorder's writer thread from the recorded robot_state and ContactSet
// samples (never on the tick thread); schemas in omgidl, messages in CDR.
#pragma once

#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/recorder.hpp"

namespace foothold::tools {
namespace mcap = runtime::mcap;
/// Adds the channels when the recording has a RobotState channel and the deployment names a
/// URDF (a `robot` or `urdf` parameter); the terrain from a `scene` parameter. Else nothing.
void add_foxglove_channels(runtime::Recorder& recorder, const runtime::Deployment& deployment);
}  // namespace foothold::tools
