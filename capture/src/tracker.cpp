// Polhemus tracker logs: Fastrak ASCII records (position + azimuth/elevation/roll) and
// Liberty/Patriot CSV exports (position + quaternion), and the table/wrist calibration.
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "device_common.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::capture {

double metres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kInch:
      return 0.0254;
    case LengthUnit::kCentimetre:
      return 0.01;
    case LengthUnit::kMetre:
      return 1.0;
  }
  DEXPBD_DEMAND(false, "unknown LengthUnit");
  return 1.0;
}

Eigen::Matrix3d polhemus_rotation(double azimuth, double elevation, double roll) {
  return (Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(elevation, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

TrackerLog read_fastrak_ascii(const std::filesystem::path& path, LengthUnit unit,
                              const std::set<int>& stations, const ParseOptions& options) {
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  const double scale = metres_per(unit);
  internal::RecordReader reader(path, "fastrak", options);
  TrackerLog log;
  for (int s : stations) log.X_TrackerSensor[s];
  std::map<int, std::optional<double>> last;
  std::string_view line;
  while (reader.next_line(line)) {
    reader.count_record();
    const auto tokens = internal::split_whitespace(line);
    if (!reader.field_count(tokens.size(), 8,
                            "host time, station, x y z, azimuth elevation roll [deg]")) {
      continue;
    }
    double t = 0.0;
    long station = 0;
    if (!reader.number(tokens[0], "host time", t) ||
        !reader.integer(tokens[1], "station", 1, 32, station)) {
      continue;
    }
    if (!stations.contains(static_cast<int>(station))) {
      reader.reject("station " + std::to_string(station) +
                    " is not declared by the session: expected one of the declared stations");
      continue;
    }
    static const std::array<const char*, 6> kFields = {"x",       "y",         "z",
                                                       "azimuth", "elevation", "roll"};
    std::array<double, 6> v{};
    bool ok = true;
    for (std::size_t i = 0; i < 6 && ok; ++i) ok = reader.number(tokens[2 + i], kFields[i], v[i]);
    if (!ok) continue;
    std::optional<double>& previous = last[static_cast<int>(station)];
    if (!reader.time_after(t, previous)) continue;
    previous = t;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = scale * Eigen::Vector3d(v[0], v[1], v[2]);
    X.linear() = polhemus_rotation(kRadPerDeg * v[3], kRadPerDeg * v[4], kRadPerDeg * v[5]);
    PoseStream& stream = log.X_TrackerSensor[static_cast<int>(station)];
    stream.t.push_back(t);
    stream.values.push_back(X);
    stream.lines.push_back(reader.line());
  }
  log.report = reader.take_report();
  return log;
}

namespace {

// Column indices of one Liberty sensor: w x y z loc_x loc_y loc_z.
struct LibertyColumns {
  std::array<int, 7> index{-1, -1, -1, -1, -1, -1, -1};
};

// "w3" -> (0, 3); "loc3_y" -> (5, 3); nothing for other names.
std::optional<std::pair<int, int>> liberty_column(std::string_view name) {
  int slot = -1;
  std::string_view number;
  if (name.starts_with("loc") && name.size() > 5 && name[name.size() - 2] == '_') {
    const char axis = name.back();
    slot = axis == 'x' ? 4 : axis == 'y' ? 5 : axis == 'z' ? 6 : -1;
    number = name.substr(3, name.size() - 5);
  } else if (name.size() > 1) {
    const char c = name.front();
    slot = c == 'w' ? 0 : c == 'x' ? 1 : c == 'y' ? 2 : c == 'z' ? 3 : -1;
    number = name.substr(1);
  }
  const std::optional<long> sensor = internal::to_integer(number);
  if (slot < 0 || !sensor || *sensor < 1 || *sensor > 32) return std::nullopt;
  return std::pair<int, int>{slot, static_cast<int>(*sensor)};
}

}  // namespace

TrackerLog read_liberty_csv(const std::filesystem::path& path, LengthUnit unit,
                            const std::set<int>& stations, const ParseOptions& options) {
  const double scale = metres_per(unit);
  internal::RecordReader reader(path, "liberty", options);
  TrackerLog log;
  std::string_view line;
  if (!reader.next_line(line)) {
    throw InputError(path.string(), "empty file: expected the header 'Time,w1,x1,y1,z1,...'");
  }
  // Owned copies: `line` points into the reader's buffer, which the next line overwrites.
  const auto header_views = internal::split_on(line, ',');
  const std::vector<std::string> header(header_views.begin(), header_views.end());
  if (header.empty() || header[0] != "Time") {
    throw InputError(reader.where(), "expected the header to start with 'Time'");
  }
  std::map<int, LibertyColumns> sensors;
  for (std::size_t c = 1; c < header.size(); ++c) {
    const auto column = liberty_column(header[c]);
    if (!column) {
      throw InputError(reader.where(), "unknown column '" + std::string(header[c]) +
                                           "': expected w<i>, x<i>, y<i>, z<i> or loc<i>_x/y/z");
    }
    int& index = sensors[column->second].index[static_cast<std::size_t>(column->first)];
    if (index >= 0) {
      throw InputError(reader.where(), "column '" + std::string(header[c]) + "' given twice");
    }
    index = static_cast<int>(c);
  }
  for (auto it = sensors.begin(); it != sensors.end();) {
    const int s = it->first;
    for (int index : it->second.index) {
      if (index < 0) {
        throw InputError(reader.where(), "sensor " + std::to_string(s) +
                                             ": expected all of w, x, y, z, loc_x, loc_y, loc_z");
      }
    }
    if (!stations.contains(s)) {
      reader.ignore("sensor " + std::to_string(s) +
                    " in the header is not declared by the session: expected only declared "
                    "stations; its columns are ignored");
      it = sensors.erase(it);
      continue;
    }
    ++it;
  }
  for (int s : stations) log.X_TrackerSensor[s];
  std::optional<double> last;
  while (reader.next_line(line)) {
    reader.count_record();
    const auto fields = internal::split_on(line, ',');
    if (!reader.field_count(fields.size(), header.size(), "one per header column")) continue;
    double t = 0.0;
    if (!reader.number(fields[0], "Time", t)) continue;
    std::vector<std::pair<int, Eigen::Isometry3d>> poses;
    bool ok = true;
    for (const auto& [s, columns] : sensors) {
      std::array<double, 7> v{};
      for (std::size_t i = 0; i < 7 && ok; ++i) {
        const auto index = static_cast<std::size_t>(columns.index[i]);
        ok = reader.number(fields[index], header[index], v[i]);
      }
      Eigen::Quaterniond q;
      ok = ok && reader.unit_quaternion(Eigen::Vector4d(v[0], v[1], v[2], v[3]), q);
      if (!ok) break;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = scale * Eigen::Vector3d(v[4], v[5], v[6]);
      X.linear() = q.toRotationMatrix();
      poses.emplace_back(s, X);
    }
    if (!ok || !reader.time_after(t, last)) continue;
    last = t;
    for (const auto& [s, X] : poses) {
      log.X_TrackerSensor[s].t.push_back(t);
      log.X_TrackerSensor[s].values.push_back(X);
      log.X_TrackerSensor[s].lines.push_back(reader.line());
    }
  }
  log.report = reader.take_report();
  return log;
}

PoseStream apply_tracker_calibration(const PoseStream& X_TrackerSensor,
                                     const Eigen::Isometry3d& X_TableTracker,
                                     const Eigen::Isometry3d& X_SensorWrist) {
  PoseStream X_TableWrist;
  X_TableWrist.t = X_TrackerSensor.t;
  X_TableWrist.lines = X_TrackerSensor.lines;
  X_TableWrist.values.reserve(X_TrackerSensor.values.size());
  for (const Eigen::Isometry3d& X_TS : X_TrackerSensor.values) {
    X_TableWrist.values.push_back(X_TableTracker * X_TS * X_SensorWrist);
  }
  return X_TableWrist;
}

}  // namespace dexpbd::capture
