// Session import: device logs -> synchronised demonstration (capture/import.hpp).
#include "dexpbd/capture/import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "dexpbd/capture/contacts.hpp"
#include "dexpbd/capture/resample.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"

namespace dexpbd::capture {

namespace fs = std::filesystem;
using core::Json;

namespace {

std::string format_seconds(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4f", s);
  return buf;
}

template <typename Stream>
void shift(Stream& stream, double offset) {
  for (double& t : stream.t) t += offset;
}

// One device stream on its way to the timeline.
struct DeviceEntry {
  std::string device;  // e.g. "right.glove"
  fs::path file;
  double clock_offset_s = 0.0;
  ParseReport report;
  bool vision = false;
  int gaps = 0;     // gaps longer than the limit inside the timeline (streams, not vision)
  int samples = 0;  // valid samples on the timeline
  int missing = 0;
};

// Gaps longer than max_gap between consecutive samples that overlap [t0, t1]. Strict: throws
// naming the file and the line of the sample after the gap.
template <typename Stream>
int check_gaps(const Stream& s, double t0, double t1, double max_gap, bool strict,
               const fs::path& file) {
  int gaps = 0;
  for (std::size_t i = 1; i < s.t.size(); ++i) {
    const double a = s.t[i - 1], b = s.t[i];
    if (b - a <= max_gap + kTimeTolerance || b < t0 || a > t1) continue;
    ++gaps;
    if (strict) {
      const std::string line = i < s.lines.size() ? std::to_string(s.lines[i]) : "?";
      const std::string previous = i - 1 < s.lines.size() ? std::to_string(s.lines[i - 1]) : "?";
      throw InputError(file.string() + ":" + line,
                       "gap of " + format_seconds(b - a) + " s since the previous sample (line " +
                           previous + ") exceeds the gap limit " + format_seconds(max_gap) +
                           " s (max_gap_s); the samples in between would be missing (import "
                           "with --lenient to keep them marked missing, or raise --max-gap)");
    }
  }
  return gaps;
}

template <typename T>
void count(DeviceEntry& e, const Resampled<T>& r) {
  e.samples = static_cast<int>(std::count(r.valid.begin(), r.valid.end(), 1));
  e.missing = r.missing;
}

Json device_json(const DeviceEntry& e) {
  Json j = e.report.to_json();
  j["device"] = e.device;
  j["file"] = e.file.string();
  j["clock_offset_s"] = e.clock_offset_s;
  j["samples"] = e.samples;
  j["missing"] = e.missing;
  j["gaps"] = e.gaps;
  return j;
}

}  // namespace

Demonstration import_session(const Session& session, const ImportOptions& options) {
  const double rate = options.rate_hz.value_or(session.rate_hz);
  const double max_gap = options.max_gap_s.value_or(session.max_gap_s);
  const double threshold = options.contact_threshold.value_or(session.contact_threshold);
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    throw InputError("import", "rate_hz must be a positive number");
  }
  if (!(max_gap > 0.0)) throw InputError("import", "max_gap_s must be positive");
  if (!(threshold >= 0.0)) throw InputError("import", "contact threshold must be >= 0");
  const ParseOptions& parse = options.parse;
  const bool strict = parse.strict;

  Demonstration demo;
  demo.name = session.name;
  demo.task = session.task;
  demo.rate_hz = rate;
  demo.table = session.table;
  for (core::SceneObstacle o : session.obstacles) {
    if (o.kind == core::SceneObstacle::Kind::kMesh) o.mesh = session.resolve(o.mesh);
    demo.obstacles.push_back(std::move(o));
  }
  std::vector<DeviceEntry> devices;
  const auto source = [&](const std::string& device, const fs::path& file) {
    demo.provenance.push_back(describe_source_file(device, file));
  };

  // ---- Parse every device log, device clocks -> session clock.
  struct HandStreams {
    std::optional<VectorStream> q;
    std::optional<PoseStream> X_WWrist;
    std::optional<TactileLog> tactile;
    int q_device = -1, wrist_device = -1, tactile_device = -1;
  };
  std::vector<HandStreams> hand_streams(session.hands.size());
  for (std::size_t h = 0; h < session.hands.size(); ++h) {
    const HandSource& hs = session.hands[h];
    const std::string side = core::to_string(hs.hand.side);
    if (hs.glove) {
      const fs::path file = session.resolve(hs.glove->file);
      GloveLog log;
      if (hs.glove->format == GloveSource::Format::kRaw) {
        const fs::path cal = session.resolve(hs.glove->calibration);
        log = read_glove_raw(file, load_glove_calibration(cal), parse);
        source(side + ".glove.calibration", cal);
      } else {
        log = read_glove_export(file, parse);
        source(side + ".glove.header", fs::path(file.string() + ".header"));
      }
      source(side + ".glove", file);
      shift(log.q, hs.glove->clock_offset_s);
      hand_streams[h].q = std::move(log.q);
      hand_streams[h].q_device = static_cast<int>(devices.size());
      devices.push_back({side + ".glove", file, hs.glove->clock_offset_s, std::move(log.report)});
    }
    if (hs.tactile) {
      const fs::path file = session.resolve(hs.tactile->file);
      const fs::path cal = session.resolve(hs.tactile->calibration);
      TactileLog log = read_tactile(file, load_tactile_calibration(cal), parse);
      source(side + ".tactile.calibration", cal);
      source(side + ".tactile", file);
      shift(log.forces, hs.tactile->clock_offset_s);
      hand_streams[h].tactile_device = static_cast<int>(devices.size());
      devices.push_back(
          {side + ".tactile", file, hs.tactile->clock_offset_s, std::move(log.report)});
      hand_streams[h].tactile = std::move(log);
    }
  }
  for (const TrackerSource& ts : session.trackers) {
    std::set<int> stations;
    for (const HandSource& hs : session.hands) {
      if (hs.tracker == ts.name) stations.insert(hs.station);
    }
    const fs::path file = session.resolve(ts.file);
    TrackerLog log = ts.format == TrackerSource::Format::kFastrakAscii
                         ? read_fastrak_ascii(file, ts.unit, stations, parse)
                         : read_liberty_csv(file, ts.unit, stations, parse);
    source("tracker." + ts.name, file);
    const int device = static_cast<int>(devices.size());
    devices.push_back({"tracker." + ts.name, file, ts.clock_offset_s, std::move(log.report)});
    for (std::size_t h = 0; h < session.hands.size(); ++h) {
      const HandSource& hs = session.hands[h];
      if (hs.tracker != ts.name) continue;
      PoseStream X_WWrist = apply_tracker_calibration(log.X_TrackerSensor[hs.station],
                                                      ts.X_WTracker, hs.X_SensorWrist);
      shift(X_WWrist, ts.clock_offset_s);
      hand_streams[h].X_WWrist = std::move(X_WWrist);
      hand_streams[h].wrist_device = device;
    }
  }
  std::map<std::string, ObjectDetections> detections;
  int vision_device = -1;
  if (session.vision) {
    const VisionSource& vs = *session.vision;
    const fs::path file = session.resolve(vs.file);
    std::set<std::string> labels;
    for (const TrackedObject& o : vs.objects) labels.insert(o.label);
    VisionLog log = read_vision_csv(file, labels, parse);
    source("vision", file);
    for (auto& [label, d] : log.objects) {
      shift(d.X_CameraObject, vs.clock_offset_s);
      for (Eigen::Isometry3d& X : d.X_CameraObject.values) X = vs.X_WCamera * X;
    }
    detections = std::move(log.objects);
    vision_device = static_cast<int>(devices.size());
    devices.push_back({"vision", file, vs.clock_offset_s, std::move(log.report), true});
  }

  // ---- The timeline.
  double t_begin = std::numeric_limits<double>::infinity();
  double t_end = -std::numeric_limits<double>::infinity();
  const auto extend = [&](const std::vector<double>& t) {
    if (t.empty()) return;
    t_begin = std::min(t_begin, t.front());
    t_end = std::max(t_end, t.back());
  };
  for (const HandStreams& s : hand_streams) {
    if (s.q) extend(s.q->t);
    if (s.X_WWrist) extend(s.X_WWrist->t);
    if (s.tactile) extend(s.tactile->forces.t);
  }
  for (const auto& [label, d] : detections) extend(d.X_CameraObject.t);
  if (session.start_s) {
    t_begin = *session.start_s;
    t_end = *session.end_s;
  }
  if (!(t_end >= t_begin)) {
    throw InputError(session.name, "no device recorded any sample: the timeline is empty");
  }
  const std::vector<double> timeline = uniform_timeline(t_begin, t_end, rate);
  const std::size_t n = timeline.size();
  demo.t.resize(n);
  for (std::size_t k = 0; k < n; ++k) demo.t[k] = static_cast<double>(k) / rate;
  ResampleOptions resample_options;
  resample_options.rate_hz = rate;
  resample_options.max_gap = max_gap;

  // ---- Hands.
  for (std::size_t h = 0; h < session.hands.size(); ++h) {
    const HandSource& hs = session.hands[h];
    HandStreams& s = hand_streams[h];
    HandTrack track;
    track.name = core::to_string(hs.hand.side);
    track.hand = hs.hand;
    track.hand.name_prefix.clear();
    if (s.q) {
      DeviceEntry& e = devices[static_cast<std::size_t>(s.q_device)];
      e.gaps = check_gaps(*s.q, t_begin, t_end, max_gap, strict, e.file);
      auto r = resample(*s.q, timeline, resample_options);
      count(e, r);
      track.q = std::move(r.values);
      track.q_valid = std::move(r.valid);
      for (std::size_t k = 0; k < n; ++k) {
        if (!track.q_valid[k]) track.q[k] = Eigen::VectorXd::Zero(kHandJoints);
      }
    }
    if (s.X_WWrist) {
      DeviceEntry& e = devices[static_cast<std::size_t>(s.wrist_device)];
      const int gaps = check_gaps(*s.X_WWrist, t_begin, t_end, max_gap, strict, e.file);
      auto r = resample(*s.X_WWrist, timeline, resample_options);
      // A tracker entry may carry several stations: accumulate.
      e.gaps += gaps;
      e.samples += static_cast<int>(std::count(r.valid.begin(), r.valid.end(), 1));
      e.missing += r.missing;
      track.X_WWrist = std::move(r.values);
      track.wrist_valid = std::move(r.valid);
    }
    if (s.tactile) {
      DeviceEntry& e = devices[static_cast<std::size_t>(s.tactile_device)];
      e.gaps = check_gaps(s.tactile->forces, t_begin, t_end, max_gap, strict, e.file);
      auto r = resample(s.tactile->forces, timeline, resample_options);
      count(e, r);
      track.force_channels = s.tactile->segments;
      track.forces = std::move(r.values);
      track.forces_valid = std::move(r.valid);
      for (std::size_t k = 0; k < n; ++k) {
        if (!track.forces_valid[k]) track.forces[k] = Eigen::VectorXd::Zero(kTactileChannels);
      }
    }
    demo.hands.push_back(std::move(track));
  }

  // ---- Objects.
  if (session.vision) {
    DeviceEntry& e = devices[static_cast<std::size_t>(vision_device)];
    for (const TrackedObject& o : session.vision->objects) {
      const ObjectDetections& d = detections[o.label];
      ObjectTrack track;
      track.name = o.name;
      track.object_id = o.object_id;
      auto r = resample(d.X_CameraObject, timeline, resample_options);
      e.gaps += r.gaps;
      e.samples += static_cast<int>(std::count(r.valid.begin(), r.valid.end(), 1));
      e.missing += r.missing;
      VectorStream confidence;
      confidence.t = d.X_CameraObject.t;
      for (double c : d.confidence) confidence.values.push_back(Eigen::VectorXd::Constant(1, c));
      const auto rc = resample(confidence, timeline, resample_options);
      track.X_WO = std::move(r.values);
      track.valid = std::move(r.valid);
      track.confidence.resize(n);
      for (std::size_t k = 0; k < n; ++k) {
        track.confidence[k] = track.valid[k] && rc.valid[k] ? rc.values[k](0) : 0.0;
      }
      demo.objects.push_back(std::move(track));
    }
  }

  // A declared device without a single sample on the timeline is an error in strict mode.
  for (const DeviceEntry& e : devices) {
    if (e.samples == 0 && strict) {
      throw InputError(e.file.string(), "the " + e.device +
                                            " log has no sample inside the timeline [" +
                                            format_seconds(t_begin) + ", " + format_seconds(t_end) +
                                            "] s (check its clock_offset_s in the session)");
    }
  }

  // ---- Contacts.
  int contact_count = 0;
  if (options.contacts && (!demo.objects.empty())) {
    if (options.objects_root.empty()) {
      throw InputError(session.name,
                       "the session tracks objects: an objects folder is needed "
                       "for their meshes (ImportOptions::objects_root)");
    }
    core::ObjectLibrary library(options.objects_root);
    ContactOptions contact_options;
    contact_options.threshold = threshold;
    demo.contacts = compute_contacts(demo, demo.obstacles, library, contact_options);
    contact_count = static_cast<int>(demo.contacts.size());
  }

  Json report = Json::object();
  report["devices"] = Json::array();
  for (const DeviceEntry& e : devices) report["devices"].push_back(device_json(e));
  report["timeline"] = {{"start_s", t_begin},
                        {"end_s", t_end},
                        {"rate_hz", rate},
                        {"samples", n},
                        {"max_gap_s", max_gap}};
  report["mode"] = strict ? "strict" : "lenient";
  std::map<std::string, int> pairs;
  for (const ContactSample& c : demo.contacts) ++pairs[c.a + " - " + c.b];
  report["contacts"] = {{"threshold_m", threshold}, {"count", contact_count}, {"pairs", pairs}};
  demo.import_report = report;
  validate(demo, session.name);
  return demo;
}

Demonstration import_session_file(const fs::path& session_file, const ImportOptions& options) {
  const Session session = load_session(session_file);
  Demonstration demo = import_session(session, options);
  demo.provenance.insert(demo.provenance.begin(), describe_source_file("session", session_file));
  return demo;
}

}  // namespace dexpbd::capture
