// Recordings of foothold runs: what an MCAP file of a run holds, beside the samples.
//
//   schemas    one per topic type: encoding "omgidl", name "foothold::msg::X", data the IDL
//              text (idl/common.idl then the type's own file, preprocessor lines removed), so
//              generic tools (Foxglove, @foxglove/omgidl-serialization) decode the samples;
//   channels   one per recorded topic, message encoding "cdr" (the bytes DDS carries); log
//              and publish time = tick x base period, in ns; sequence = per-channel count;
//              derived channels (metadata kDerivedChannel) are computed from those samples;
//   metadata   "foothold.deployment" (name, file, period, mode, duration, process, ticks
//              per second) and "foothold.files" (component.parameter -> attachment name);
//   attachments the deployment file and every file a component parameter names (the robot's
//              URDF, the terrain scene, postures...), so a replay needs no other file.
#pragma once

#include <memory>
#include <string>

#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/recorder.hpp"

namespace foothold::runtime {

/// The omgidl schema text of a foothold topic type. Throws std::invalid_argument if unknown.
std::string idl_schema_text(const std::string& type_name);

/// Opens the recording of a run of `deployment` (the <process> `process`, or all when
/// empty): creates the file (throws naming the path), writes the metadata and attachments.
std::unique_ptr<Recorder> open_recording(const std::string& path, const Deployment& deployment,
                                         const std::string& process);

/// Name of the metadata record that describes the deployment.
inline constexpr const char* kDeploymentMetadata = "foothold.deployment";
inline constexpr const char* kFilesMetadata = "foothold.files";
/// Channel metadata key of a derived channel (computed from recorded samples, e.g. the
/// Foxglove scene topics); its value names the sources. `record diff` skips such channels.
inline constexpr const char* kDerivedChannel = "foothold.derived_from";

}  // namespace foothold::runtime
