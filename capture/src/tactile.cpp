// Tactile glove: 10 force-sensing-resistor channels per hand in raw ADC counts, converted to
// newtons through a per-channel monotone piecewise-linear calibration table.
#include <algorithm>
#include <cmath>
#include <string>

#include "device_common.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::capture {
namespace {

// Segments a tactile channel may sit on: the hand model's phalanx links and the palm.
bool known_segment(const std::string& name) {
  static const std::set<std::string> kSegments = [] {
    std::set<std::string> s = {"palm", "thumb_metacarpal", "thumb_proximal", "thumb_distal"};
    for (const char* f : {"index", "middle", "ring", "little"}) {
      for (const char* p : {"_proximal", "_middle", "_distal"}) s.insert(std::string(f) + p);
    }
    return s;
  }();
  return kSegments.contains(name);
}

}  // namespace

double TactileChannel::force(double counts) const {
  DEXPBD_DEMAND(adc.size() >= 2 && adc.size() == newtons.size(), "invalid tactile curve");
  if (counts <= adc.front()) return newtons.front();
  if (counts >= adc.back()) return newtons.back();
  const auto upper = std::upper_bound(adc.begin(), adc.end(), counts);
  const auto i = static_cast<std::size_t>(upper - adc.begin());
  const double s = (counts - adc[i - 1]) / (adc[i] - adc[i - 1]);
  return newtons[i - 1] + s * (newtons[i] - newtons[i - 1]);
}

std::vector<TactileChannel> load_tactile_calibration(const std::filesystem::path& path) {
  const std::string file = path.string();
  const core::Json j = core::read_json_file(path);
  const core::Json& channels = core::require_field(j, "channels", file);
  if (!channels.is_array() || channels.size() != static_cast<std::size_t>(kTactileChannels)) {
    throw InputError(file + ": channels",
                     "expected " + std::to_string(kTactileChannels) + " channels, got " +
                         (channels.is_array() ? std::to_string(channels.size())
                                              : std::string(channels.type_name())));
  }
  std::vector<TactileChannel> calibration;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string where = file + ": channels[" + std::to_string(c) + "]";
    TactileChannel channel;
    channel.segment = core::require_string(channels[c], "segment", where);
    if (!known_segment(channel.segment)) {
      throw InputError(where + ".segment",
                       "unknown segment '" + channel.segment +
                           "': expected a hand link such as thumb_distal, index_middle or palm");
    }
    const core::Json& curve = core::require_field(channels[c], "curve_adc_newtons", where);
    if (!curve.is_array() || curve.size() < 2) {
      throw InputError(where + ".curve_adc_newtons", "expected at least 2 [adc, newtons] points");
    }
    for (std::size_t k = 0; k < curve.size(); ++k) {
      const std::string at = where + ".curve_adc_newtons[" + std::to_string(k) + "]";
      const Eigen::VectorXd point = core::vector_from_json(curve[k], at);
      if (point.size() != 2) throw InputError(at, "expected [adc, newtons]");
      if (k > 0 && !(point(0) > channel.adc.back())) {
        throw InputError(at, "expected ADC counts strictly increasing along the curve");
      }
      if (k > 0 && point(1) < channel.newtons.back()) {
        throw InputError(at, "expected forces non-decreasing along the curve (monotone)");
      }
      if (point(1) < 0.0) throw InputError(at, "expected a non-negative force");
      channel.adc.push_back(point(0));
      channel.newtons.push_back(point(1));
    }
    calibration.push_back(std::move(channel));
  }
  return calibration;
}

TactileLog read_tactile(const std::filesystem::path& path,
                        const std::vector<TactileChannel>& calibration,
                        const ParseOptions& options) {
  internal::RecordReader reader(path, "tactile", options);
  if (calibration.size() != static_cast<std::size_t>(kTactileChannels)) {
    throw InputError(path.string(), "the tactile calibration has " +
                                        std::to_string(calibration.size()) +
                                        " channels, expected " + std::to_string(kTactileChannels));
  }
  TactileLog log;
  for (const TactileChannel& channel : calibration) log.segments.push_back(channel.segment);
  std::optional<double> last;
  std::string_view line;
  while (reader.next_line(line)) {
    reader.count_record();
    const auto tokens = internal::split_whitespace(line);
    if (!reader.field_count(tokens.size(), 1 + kTactileChannels, "host time, then 10 ADC counts")) {
      continue;
    }
    double t = 0.0;
    if (!reader.number(tokens[0], "host time", t)) continue;
    Eigen::VectorXd f(kTactileChannels);
    bool ok = true;
    std::string clamped;
    for (std::size_t c = 0; c < calibration.size() && ok; ++c) {
      long counts = 0;
      ok = reader.integer(tokens[1 + c], "channel " + std::to_string(c), 0, 1L << 24, counts);
      const TactileChannel& channel = calibration[c];
      const auto x = static_cast<double>(counts);
      // Below the table is the FSR's dead band (no load), above it the sensor saturates.
      if (ok && x > channel.adc.back() && clamped.empty()) {
        clamped = "channel " + std::to_string(c) + " count " + std::to_string(counts) +
                  " above its calibration table: clamped to the table's last force";
      }
      f(static_cast<Eigen::Index>(c)) = channel.force(x);
    }
    if (!ok || !reader.time_after(t, last)) continue;
    if (!clamped.empty()) reader.repair(clamped);
    last = t;
    log.forces.t.push_back(t);
    log.forces.values.push_back(f);
    log.forces.lines.push_back(reader.line());
  }
  log.report = reader.take_report();
  return log;
}

}  // namespace dexpbd::capture
