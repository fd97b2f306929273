// CyberGlove II raw logs with a gain/offset/mapping calibration, and calibrated exports with a
// calendar time stamp and a sidecar column header.
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "device_common.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"

namespace dexpbd::capture {
namespace {

Eigen::VectorXd per_sensor(const core::Json& j, const std::string& key, const std::string& file) {
  const std::string where = file + ": " + key;
  const core::Json& field = core::require_field(j, key, file);
  if (!field.is_array() || field.size() != static_cast<std::size_t>(kGloveSensors)) {
    throw InputError(where, "expected " + std::to_string(kGloveSensors) +
                                " numbers (one per sensor), got " +
                                (field.is_array() ? std::to_string(field.size()) + " entries"
                                                  : std::string(field.type_name())));
  }
  return core::vector_from_json(field, where);
}

}  // namespace

GloveCalibration load_glove_calibration(const std::filesystem::path& path) {
  const std::string file = path.string();
  const core::Json j = core::read_json_file(path);
  const double sensors = core::require_number(j, "sensors", file);
  if (sensors != kGloveSensors) {
    throw InputError(file + ": sensors", "the calibration is for " + j["sensors"].dump() +
                                             " sensors, expected " + std::to_string(kGloveSensors) +
                                             " (CyberGlove II)");
  }
  GloveCalibration calibration;
  calibration.gain = per_sensor(j, "gain_rad_per_count", file);
  calibration.offset = per_sensor(j, "offset_rad", file);
  calibration.mapping = Eigen::MatrixXd::Zero(kHandJoints, kGloveSensors);
  const core::Json& joints = core::require_field(j, "joints", file);
  if (!joints.is_object()) throw InputError(file + ": joints", "expected an object");
  for (const auto& [name, terms] : joints.items()) {
    const std::string where = file + ": joints." + name;
    const int row = internal::hand_joint_index(name);
    if (row < 0) {
      throw InputError(where,
                       "unknown joint; expected one of core::human_hand_joint_names() "
                       "(e.g. thumb_cmc_rotation, index_mcp_abduction)");
    }
    if (!terms.is_array()) throw InputError(where, "expected an array of [sensor, coefficient]");
    for (std::size_t k = 0; k < terms.size(); ++k) {
      const std::string at = where + "[" + std::to_string(k) + "]";
      const core::Json& term = terms[k];
      if (!term.is_array() || term.size() != 2 || !term[0].is_number_integer() ||
          !term[1].is_number()) {
        throw InputError(at, "expected [sensor index, coefficient]");
      }
      const int sensor = term[0].get<int>();
      if (sensor < 0 || sensor >= kGloveSensors) {
        throw InputError(at, "sensor index " + std::to_string(sensor) + " out of range [0, " +
                                 std::to_string(kGloveSensors - 1) + "]");
      }
      const double c = term[1].get<double>();
      if (!std::isfinite(c)) throw InputError(at, "expected a finite coefficient");
      calibration.mapping(row, sensor) += c;
    }
  }
  return calibration;
}

GloveLog read_glove_raw(const std::filesystem::path& path, const GloveCalibration& calibration,
                        const ParseOptions& options) {
  DEXPBD_DEMAND(
      calibration.gain.size() == kGloveSensors && calibration.offset.size() == kGloveSensors &&
          calibration.mapping.rows() == kHandJoints && calibration.mapping.cols() == kGloveSensors,
      "glove calibration of the wrong size");
  internal::RecordReader reader(path, "glove_raw", options);
  GloveLog log;
  std::optional<double> last;
  Eigen::VectorXd angle(kGloveSensors);
  std::string_view line;
  while (reader.next_line(line)) {
    reader.count_record();
    const auto tokens = internal::split_whitespace(line);
    if (!reader.field_count(tokens.size(), 1 + kGloveSensors, "host time, then 22 sensor values")) {
      continue;
    }
    double t = 0.0;
    if (!reader.number(tokens[0], "host time", t)) continue;
    bool ok = true;
    for (int k = 0; k < kGloveSensors && ok; ++k) {
      long raw = 0;
      ok = reader.integer(tokens[static_cast<std::size_t>(k) + 1], "sensor " + std::to_string(k), 0,
                          255, raw);
      angle(k) = calibration.gain(k) * static_cast<double>(raw) + calibration.offset(k);
    }
    if (!ok || !reader.time_after(t, last)) continue;
    last = t;
    log.q.t.push_back(t);
    log.q.values.push_back(calibration.mapping * angle);
    log.q.lines.push_back(reader.line());
  }
  log.report = reader.take_report();
  return log;
}

namespace {

// Seconds since the epoch, or nothing for an invalid calendar date or time of day.
std::optional<double> checked_utc_seconds(int year, int month, int day, int hour, int minute,
                                          double second) {
  using namespace std::chrono;
  if (month < 1 || month > 12 || day < 1 || day > 31) return std::nullopt;
  const year_month_day date{std::chrono::year{year},
                            std::chrono::month{static_cast<unsigned>(month)},
                            std::chrono::day{static_cast<unsigned>(day)}};
  if (!date.ok()) return std::nullopt;
  if (hour < 0 || hour > 23 || minute < 0 || minute > 59 || !(second >= 0.0 && second < 60.0)) {
    return std::nullopt;
  }
  const double midnight =
      static_cast<double>(duration_cast<seconds>(sys_days{date}.time_since_epoch()).count());
  return midnight + 3600.0 * hour + 60.0 * minute + second;
}

}  // namespace

double utc_seconds(int year, int month, int day, int hour, int minute, double second,
                   const std::string& where) {
  const std::optional<double> t = checked_utc_seconds(year, month, day, hour, minute, second);
  if (!t) {
    std::ostringstream what;
    what << "invalid date/time " << year << "-" << month << "-" << day << " " << hour << ":"
         << minute << ":" << second << ": expected a calendar date and hh 0-23, mm 0-59, "
         << "ss.sss in [0, 60)";
    throw InputError(where, what.str());
  }
  return *t;
}

namespace {

// The sidecar "<export>.header": "columns N", then N lines each a joint name or "-".
std::vector<int> read_export_header(const std::filesystem::path& path) {
  std::filesystem::path header = path;
  header += ".header";
  if (!std::filesystem::exists(header)) {
    throw InputError(header.string(),
                     "sidecar header not found: a calibrated glove export needs "
                     "'<export>.header' with 'columns N' and N joint names");
  }
  internal::RecordReader reader(header, "glove_export header", ParseOptions{});
  std::string_view line;
  if (!reader.next_line(line)) {
    throw InputError(header.string(), "empty header: expected 'columns N' then N joint names");
  }
  const auto first = internal::split_whitespace(line);
  const std::optional<long> count =
      first.size() == 2 && first[0] == "columns" ? internal::to_integer(first[1]) : std::nullopt;
  if (!count || *count < 1 || *count > 1000) {
    throw InputError(reader.where(), "expected 'columns N' with N in [1, 1000]");
  }
  const long n = *count;
  std::vector<int> columns;
  std::vector<char> used(kHandJoints, 0);
  for (long c = 0; c < n; ++c) {
    if (!reader.next_line(line)) {
      throw InputError(header.string(), "expected " + std::to_string(n) +
                                            " column names after 'columns', got " +
                                            std::to_string(c));
    }
    if (line == "-") {
      columns.push_back(-1);
      continue;
    }
    const int joint = internal::hand_joint_index(line);
    if (joint < 0) {
      throw InputError(reader.where(), "unknown joint '" + std::string(line) +
                                           "': expected a human_hand_joint_names() entry or '-'");
    }
    if (used[static_cast<std::size_t>(joint)]) {
      throw InputError(reader.where(), "joint '" + std::string(line) + "' given twice");
    }
    used[static_cast<std::size_t>(joint)] = 1;
    columns.push_back(joint);
  }
  if (reader.next_line(line)) {
    throw InputError(reader.where(),
                     "unexpected line after the " + std::to_string(n) + " column names");
  }
  return columns;
}

}  // namespace

GloveLog read_glove_export(const std::filesystem::path& path, const ParseOptions& options) {
  const std::vector<int> columns = read_export_header(path);
  const std::size_t n = columns.size();
  internal::RecordReader reader(path, "glove_export", options);
  GloveLog log;
  std::optional<double> last;
  std::string_view line;
  const std::string layout = "YYYY MM DD hh mm ss.sss status, then " + std::to_string(n) +
                             " angles as the .header declares";
  while (reader.next_line(line)) {
    reader.count_record();
    const auto tokens = internal::split_whitespace(line);
    if (!reader.field_count(tokens.size(), 7 + n, layout)) continue;
    long year = 0, month = 0, day = 0, hour = 0, minute = 0, status = 0;
    double second = 0.0;
    if (!reader.integer(tokens[0], "year", 1970, 9999, year) ||
        !reader.integer(tokens[1], "month", 1, 12, month) ||
        !reader.integer(tokens[2], "day", 1, 31, day) ||
        !reader.integer(tokens[3], "hour", 0, 23, hour) ||
        !reader.integer(tokens[4], "minute", 0, 59, minute) ||
        !reader.number(tokens[5], "second", second)) {
      continue;
    }
    const std::optional<double> time =
        checked_utc_seconds(static_cast<int>(year), static_cast<int>(month), static_cast<int>(day),
                            static_cast<int>(hour), static_cast<int>(minute), second);
    if (!time) {
      reader.reject("invalid date " + std::to_string(year) + "-" + std::to_string(month) + "-" +
                    std::to_string(day) +
                    " or second: expected a calendar date, ss.sss in [0, 60)");
      continue;
    }
    const double t = *time;
    if (!reader.integer(tokens[6], "status", -2147483647L, 2147483647L, status)) continue;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(kHandJoints);
    bool ok = true;
    for (std::size_t c = 0; c < n && ok; ++c) {
      double angle = 0.0;
      ok = reader.number(tokens[7 + c], "angle column " + std::to_string(c + 1), angle);
      if (columns[c] >= 0) q(columns[c]) = angle;
    }
    if (!ok) continue;
    if (status != 0) {
      reader.drop("status " + std::to_string(status) + ": the glove flagged the sample");
      continue;
    }
    if (!reader.time_after(t, last)) continue;
    last = t;
    log.q.t.push_back(t);
    log.q.values.push_back(q);
    log.q.lines.push_back(reader.line());
  }
  log.report = reader.take_report();
  return log;
}

}  // namespace dexpbd::capture
