// `dexpbd import`: a recording session (session.hpp) -> a synchronised Demonstration. Reads every
// device log with the strict or lenient parsers, maps device clocks onto the session clock,
// resamples onto one uniform timeline (linear / SLERP, gaps marked missing), composes tracker
// calibration and sensor-to-wrist offsets, places objects from vision through the camera
// extrinsic, and computes contacts (contacts.hpp).
#pragma once

#include <filesystem>
#include <optional>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/session.hpp"

namespace dexpbd::capture {

struct ImportOptions {
  ParseOptions parse;  ///< strict (default) or lenient
  /// datasets/objects folder (object meshes for contacts). Required when the session has
  /// tracked objects.
  std::filesystem::path objects_root;
  std::optional<double> rate_hz;            ///< overrides Session::rate_hz
  std::optional<double> max_gap_s;          ///< overrides Session::max_gap_s
  std::optional<double> contact_threshold;  ///< overrides Session::contact_threshold
  bool contacts = true;
};

/// Imports a session. The result's import_report holds, per device, {"device", "file",
/// "read", "rejected", "repaired", "issues", "samples" (on the timeline), "missing", "gaps"},
/// and "timeline": {"start_s", "end_s", "rate_hz", "samples"}. Throws InputError naming file and
/// line/element on bad input (strict), a gap-free timeline that would be empty, or a stream that
/// has no valid sample at all.
///
/// Gaps: in the glove, tracker and tactile streams, two consecutive samples further apart than
/// the gap limit inside the timeline throw InputError "<file>:<line>: gap of ..." in strict mode;
/// in lenient mode the samples between are missing and the gap is counted. Vision detections
/// may drop out (occlusion) in both modes: missing and counted, never an error.
Demonstration import_session(const Session& session, const ImportOptions& options);

/// load_session + import_session; the session file itself is added to the provenance.
Demonstration import_session_file(const std::filesystem::path& session_file,
                                  const ImportOptions& options);

}  // namespace dexpbd::capture
