// Shared machinery of the device-log parsers: line reading, tokenising, number parsing and the
// strict/lenient handling of bad records (see devices.hpp).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dexpbd/capture/devices.hpp"

namespace dexpbd::capture::internal {

std::vector<std::string_view> split_whitespace(std::string_view line);
/// Splits on `separator`, trimming spaces and a trailing '\r' around each field.
std::vector<std::string_view> split_on(std::string_view line, char separator);

/// The whole token as a number (no trailing characters); may be NaN or inf.
std::optional<double> to_double(std::string_view token);
std::optional<long> to_integer(std::string_view token);

/// Reads a device log line by line and applies ParseOptions to bad records.
class RecordReader {
 public:
  /// Throws InputError when the file cannot be opened.
  RecordReader(const std::filesystem::path& path, std::string device, const ParseOptions& options);

  /// Next line that is neither blank nor a '#' comment; false at the end of the file. A trailing
  /// '\r' is removed.
  bool next_line(std::string_view& line);
  /// Counts the current line as a data record.
  void count_record() { ++report_.read; }

  /// "<file>:<line>"
  std::string where() const;
  /// 1-based number of the current line.
  int line() const { return line_; }
  /// A bad record: strict -> InputError(where(), what); lenient -> counted as rejected.
  void reject(const std::string& what);
  /// A record accepted after a repair (both modes): counted, message kept.
  void repair(const std::string& what);
  /// Something outside the records (a header column): strict -> InputError; lenient -> an
  /// issue, not counted.
  void ignore(const std::string& what);
  /// A record the device itself flagged: counted as rejected in both modes.
  void drop(const std::string& what);

  /// Parses a finite number; otherwise rejects the record (false).
  bool number(std::string_view token, const std::string& field, double& out);
  /// Parses an integer in [lo, hi]; otherwise rejects the record (false).
  bool integer(std::string_view token, const std::string& field, long lo, long hi, long& out);
  /// Requires exactly `expected` fields; otherwise rejects (false).
  bool field_count(std::size_t got, std::size_t expected, const std::string& layout);
  /// Requires t > last (the previous accepted time of the same stream), or t >= last when
  /// `allow_equal` (rows of one frame); rejects otherwise.
  bool time_after(double t, const std::optional<double>& last, bool allow_equal = false);
  /// Unit quaternion (w, x, y, z) per options.quaternion_norm_tolerance; false when rejected.
  bool unit_quaternion(const Eigen::Vector4d& wxyz, Eigen::Quaterniond& out);

  const ParseOptions& options() const { return options_; }
  ParseReport& report() { return report_; }
  ParseReport take_report() { return std::move(report_); }

 private:
  void keep_issue(const std::string& what);

  std::ifstream in_;
  std::string buffer_;
  int line_ = 0;
  ParseOptions options_;
  ParseReport report_;
};

/// The 0-based index of a hand joint name, or -1.
int hand_joint_index(std::string_view name);

}  // namespace dexpbd::capture::internal
