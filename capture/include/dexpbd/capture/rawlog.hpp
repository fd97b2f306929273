// Demonstrations as MRPT rawlogs (docs/rawlog.md): a gzip-compressed stream of MRPT serialized
// objects that MRPT's tools (RawLogViewer, rawlog-edit) open. Record 0 is a sensory frame
// holding one CObservationComment with the metadata as JSON; record k + 1 is the sensory frame
// of sample k: joint angles and forces as CObservationRawDAQ, wrist, measured frames and object
// poses as CObservationRobotPose, object confidences as CObservationRawDAQ, contacts as a
// CObservationComment (JSON). A missing sample has no observation.
// Every value is stored in binary or as shortest round-trip JSON text, so the round trip is
// exact, rotation matrices included.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"

namespace dexpbd::capture {

/// Version of the mapping demonstration -> rawlog (the "format_version" of the metadata).
inline constexpr int kRawlogFormatVersion = 1;

/// Validates the demonstration (validate(), InputError naming the path), checks that the
/// observation labels it produces are unique (e.g. an object named "right.wrist" next to a hand
/// "right" is rejected) and writes the rawlog atomically: a temporary file in the same folder,
/// read back and compared byte for byte after decompression, then renamed. Observation
/// timestamps are 1970-01-01T00:00:00Z + t[k], rounded to MRPT's 100 ns clock tick.
void export_rawlog(const Demonstration& demo, const std::filesystem::path& path);

/// Reads a rawlog written by export_rawlog. import_rawlog(p) after export_rawlog(d, p) equals d
/// exactly (bit for bit, rotations included) wherever the validity flags are 1; samples whose
/// flag is 0 come back as the fill values of load_demonstration (zeros of the stream's size,
/// identity poses). Throws InputError naming the file and the record index for a file that cannot
/// be opened, corrupt or truncated gzip data, a record that is not an MRPT object or ends early,
/// a rawlog that was not written by dexpbd (record 0 is not a comment whose JSON has
/// "format": "dexpbd.demonstration.rawlog", an unsupported format_version), malformed metadata, an
/// unexpected observation (unknown label, wrong class, duplicate, timestamp other than the
/// sample's, wrong number of values), a record count other than 1 + the number of samples; then
/// checks every rule of validate().
Demonstration import_rawlog(const std::filesystem::path& path);

/// What MRPT's own reader (mrpt::obs::CRawlog::loadFromRawLogFile) finds in a rawlog file.
struct RawlogSummary {
  struct Observation {
    std::string class_name;  ///< e.g. "mrpt::obs::CObservationRobotPose"
    std::string label;       ///< sensorLabel, e.g. "right.wrist"
    double time = 0.0;       ///< timestamp [s] after 1970-01-01T00:00:00Z
  };
  struct Record {
    std::string class_name;  ///< e.g. "mrpt::obs::CSensoryFrame"
    /// The observations of a sensory frame, or the record itself when it is an observation.
    std::vector<Observation> observations;
  };
  std::vector<Record> records;
  /// Observations per class name over the whole file.
  std::map<std::string, std::size_t> observation_counts;
};

/// Loads the file with CRawlog::loadFromRawLogFile (independent of import_rawlog) and lists its
/// records. InputError naming the file when MRPT cannot open it.
RawlogSummary summarize_rawlog(const std::filesystem::path& path);

}  // namespace dexpbd::capture
