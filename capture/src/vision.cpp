// Object poses from a vision system: one CSV row per frame and detected object.
#include <array>
#include <optional>
#include <string>

#include "device_common.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::capture {

VisionLog read_vision_csv(const std::filesystem::path& path, const std::set<std::string>& objects,
                          const ParseOptions& options) {
  static const std::array<std::string_view, 10> kHeader = {
      "time", "object_id", "x", "y", "z", "qw", "qx", "qy", "qz", "confidence"};
  internal::RecordReader reader(path, "vision", options);
  std::string_view line;
  if (!reader.next_line(line)) {
    throw InputError(
        path.string(),
        "empty file: expected the header 'time,object_id,x,y,z,qw,qx,qy,qz,confidence'");
  }
  const auto header = internal::split_on(line, ',');
  if (!std::equal(header.begin(), header.end(), kHeader.begin(), kHeader.end())) {
    throw InputError(reader.where(),
                     "expected the header 'time,object_id,x,y,z,qw,qx,qy,qz,confidence'");
  }
  VisionLog log;
  for (const std::string& id : objects) log.objects[id];
  std::optional<double> last_frame;
  std::map<std::string, std::optional<double>, std::less<>> last;
  while (reader.next_line(line)) {
    reader.count_record();
    const auto fields = internal::split_on(line, ',');
    if (!reader.field_count(fields.size(), kHeader.size(),
                            "time,object_id,x,y,z,qw,qx,qy,qz,confidence")) {
      continue;
    }
    double t = 0.0;
    if (!reader.number(fields[0], "time", t)) continue;
    const std::string id(fields[1]);
    const auto object = log.objects.find(id);
    if (object == log.objects.end()) {
      reader.reject("object '" + id + "' is not declared by the session");
      continue;
    }
    std::array<double, 8> v{};
    bool ok = true;
    for (std::size_t i = 0; i < 8 && ok; ++i) {
      ok = reader.number(fields[2 + i], std::string(kHeader[2 + i]), v[i]);
    }
    if (!ok) continue;
    const double confidence = v[7];
    if (confidence < 0.0 || confidence > 1.0) {
      reader.reject("confidence " + std::string(fields[9]) + ": expected a number in [0, 1]");
      continue;
    }
    // Rows of one frame share a time, so across objects time only has to be non-decreasing.
    if (!reader.time_after(t, last_frame, true)) continue;
    last_frame = t;
    if (confidence == 0.0) continue;  // not detected in this frame
    Eigen::Quaterniond q;
    if (!reader.unit_quaternion(Eigen::Vector4d(v[3], v[4], v[5], v[6]), q)) continue;
    std::optional<double>& previous = last[id];
    if (previous && t <= *previous) {
      reader.reject("object '" + id + "' detected twice at time " + std::string(fields[0]) +
                    ": expected one row per object and frame");
      continue;
    }
    previous = t;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    X.linear() = q.toRotationMatrix();
    ObjectDetections& detections = object->second;
    detections.X_CameraObject.t.push_back(t);
    detections.X_CameraObject.values.push_back(X);
    detections.X_CameraObject.lines.push_back(reader.line());
    detections.confidence.push_back(confidence);
  }
  log.report = reader.take_report();
  return log;
}

}  // namespace dexpbd::capture
