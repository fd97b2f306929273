#include "dexpbd/segmentation/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "activity.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::segmentation {
namespace {

constexpr const char* kOptionsWhere = "SegmentationOptions";

void check_hysteresis(const Hysteresis& h, const std::string& field) {
  if (!std::isfinite(h.enter) || !std::isfinite(h.leave) || h.enter <= 0.0)
    throw InputError(kOptionsWhere,
                     field + ": thresholds must be finite and enter > 0 (got enter " +
                         std::to_string(h.enter) + ", leave " + std::to_string(h.leave) + ")");
  if (h.leave < h.enter)
    throw InputError(kOptionsWhere, field + ": leave (" + std::to_string(h.leave) +
                                        ") must be >= enter (" + std::to_string(h.enter) +
                                        "), otherwise the hysteresis chatters");
}

core::Json hysteresis_json(const Hysteresis& h) { return {{"enter", h.enter}, {"leave", h.leave}}; }

// Per-sample evidence of the hysteresis model.
enum class Evidence { kCalm, kBetween, kActive, kUnknown };

std::vector<Evidence> evidence(const std::vector<ActivitySignal>& signals, std::size_t n) {
  std::vector<Evidence> e(n, Evidence::kCalm);
  for (std::size_t k = 0; k < n; ++k) {
    bool active = false, unknown = false, between = false;
    for (const ActivitySignal& s : signals) {
      if (!s.known[k]) {
        unknown = true;
      } else if (s.speed[k] > s.thresholds.leave) {
        active = true;
      } else if (s.speed[k] > s.thresholds.enter) {
        between = true;
      }
    }
    // A measure above its leave threshold ends a rest even when another one is unknown.
    e[k] = active
               ? Evidence::kActive
               : (unknown ? Evidence::kUnknown : (between ? Evidence::kBetween : Evidence::kCalm));
  }
  return e;
}

int boundary_of(const RestPhase& r, BoundaryPlacement placement) {
  switch (placement) {
    case BoundaryPlacement::kRestStart:
      return r.begin;
    case BoundaryPlacement::kRestEnd:
      return r.end;
    case BoundaryPlacement::kRestMiddle:
      break;
  }
  return (r.begin + r.calm_end) / 2;
}

double sample_time(const capture::Demonstration& demo, int k) {
  const int n = static_cast<int>(demo.num_samples());
  if (k < n) return demo.t[static_cast<std::size_t>(k)];
  return demo.t.back() + 1.0 / demo.rate_hz;
}

}  // namespace

void SegmentationOptions::validate() const {
  if (half_window < 1)
    throw InputError(kOptionsWhere,
                     "half_window: must be >= 1 (got " + std::to_string(half_window) + ")");
  check_hysteresis(finger_joint_speed, "finger_joint_speed");
  check_hysteresis(fingertip_speed, "fingertip_speed");
  check_hysteresis(force_rate, "force_rate");
  check_hysteresis(wrist_linear_speed, "wrist_linear_speed");
  check_hysteresis(wrist_angular_speed, "wrist_angular_speed");
  if (!(min_rest_s >= 0.0) || !std::isfinite(min_rest_s))
    throw InputError(kOptionsWhere, "min_rest_s: must be finite and >= 0 (got " +
                                        std::to_string(min_rest_s) + ")");
  if (!(min_segment_s >= 0.0) || !std::isfinite(min_segment_s))
    throw InputError(kOptionsWhere, "min_segment_s: must be finite and >= 0 (got " +
                                        std::to_string(min_segment_s) + ")");
}

core::Json SegmentationOptions::to_json() const {
  return {{"half_window", half_window},
          {"finger_joint_speed_rad_s", hysteresis_json(finger_joint_speed)},
          {"fingertip_speed_m_s", hysteresis_json(fingertip_speed)},
          {"force_rate_N_s", hysteresis_json(force_rate)},
          {"wrist_linear_speed_m_s", hysteresis_json(wrist_linear_speed)},
          {"wrist_angular_speed_rad_s", hysteresis_json(wrist_angular_speed)},
          {"min_rest_s", min_rest_s},
          {"min_segment_s", min_segment_s},
          {"boundary", to_string(boundary)}};
}

const char* to_string(SegmentationStatus status) {
  switch (status) {
    case SegmentationStatus::kOk:
      return "ok";
    case SegmentationStatus::kNoBoundary:
      return "no_boundary";
  }
  return "unknown";
}

const char* to_string(BoundaryPlacement placement) {
  switch (placement) {
    case BoundaryPlacement::kRestMiddle:
      return "rest_middle";
    case BoundaryPlacement::kRestStart:
      return "rest_start";
    case BoundaryPlacement::kRestEnd:
      return "rest_end";
  }
  return "unknown";
}

Segmentation segment(const capture::Demonstration& demo, const SegmentationOptions& options) {
  options.validate();
  const std::string where = "demonstration '" + demo.name + "'";
  if (demo.num_samples() == 0) throw InputError(where, "has no samples; nothing to segment");
  if (!(demo.rate_hz > 0.0) || !std::isfinite(demo.rate_hz))
    throw InputError(where, "rate_hz must be > 0 (got " + std::to_string(demo.rate_hz) + ")");
  if (std::none_of(demo.hands.begin(), demo.hands.end(), internal::hand_is_usable))
    throw InputError(where,
                     "no hand with finger data (joint angles q or measured fingertip frames) and a "
                     "wrist stream; segmentation needs both for at least one hand");

  Segmentation out;
  out.demonstration = demo.name;
  out.task = demo.task;
  out.rate_hz = demo.rate_hz;
  out.options = options;
  const std::size_t n = demo.num_samples();
  const int ni = static_cast<int>(n);
  out.num_samples = ni;
  out.signals = internal::activity_signals(demo, options);

  out.activity.assign(n, 0.0);
  for (const ActivitySignal& s : out.signals)
    for (std::size_t k = 0; k < n; ++k)
      if (s.known[k]) out.activity[k] = std::max(out.activity[k], s.normalised[k]);

  // Hysteresis: enter the rest at a calm sample, stay through samples between the thresholds,
  // leave at an active sample or when a measure becomes unknown (rest is never assumed for
  // missing data).
  const std::vector<Evidence> ev = evidence(out.signals, n);
  out.rest_raw.assign(n, 0);
  bool resting = false;
  for (std::size_t k = 0; k < n; ++k) {
    if (ev[k] == Evidence::kUnknown) ++out.stats.unknown_samples;
    if (resting) {
      resting = ev[k] == Evidence::kCalm || ev[k] == Evidence::kBetween;
    } else {
      resting = ev[k] == Evidence::kCalm;
    }
    out.rest_raw[k] = resting ? 1 : 0;
  }

  // Rest phases of at least min_rest_s; interior ones have an active sample on both sides.
  const int min_rest = static_cast<int>(std::ceil(options.min_rest_s * demo.rate_hz - 1e-9));
  std::vector<int> active_before(n + 1, 0);  // active samples in [0, k)
  for (std::size_t k = 0; k < n; ++k)
    active_before[k + 1] = active_before[k] + (ev[k] == Evidence::kActive ? 1 : 0);
  out.rest.assign(n, 0);
  for (int k = 0; k < ni;) {
    if (!out.rest_raw[static_cast<std::size_t>(k)]) {
      ++k;
      continue;
    }
    int e = k;
    while (e < ni && out.rest_raw[static_cast<std::size_t>(e)]) ++e;
    if (e - k >= std::max(min_rest, 1)) {
      RestPhase r;
      r.begin = k;
      r.end = e;
      r.calm_end = e;
      while (r.calm_end > k && ev[static_cast<std::size_t>(r.calm_end - 1)] != Evidence::kCalm)
        --r.calm_end;
      r.interior = active_before[static_cast<std::size_t>(k)] > 0 &&
                   active_before[n] - active_before[static_cast<std::size_t>(e)] > 0;
      out.rests.push_back(r);
      std::fill(out.rest.begin() + k, out.rest.begin() + e, 1);
    } else {
      ++out.stats.short_rests_ignored;
    }
    k = e;
  }
  out.stats.rest_phases = static_cast<int>(out.rests.size());

  // Boundaries from the interior rests, then merge segments shorter than min_segment_s: the
  // shortest first (the earliest on ties); it loses the boundary of its shorter rest (the later
  // one on ties); the first and the last segment can only lose their one interior boundary.
  std::vector<int> rest_of_boundary;  // index into out.rests
  std::vector<int> bounds;
  for (std::size_t i = 0; i < out.rests.size(); ++i) {
    if (!out.rests[i].interior) continue;
    const int b = boundary_of(out.rests[i], options.boundary);
    if (b <= 0 || b >= ni || (!bounds.empty() && b <= bounds.back())) continue;
    bounds.push_back(b);
    rest_of_boundary.push_back(static_cast<int>(i));
  }
  const int min_segment = static_cast<int>(std::ceil(options.min_segment_s * demo.rate_hz - 1e-9));
  while (!bounds.empty()) {
    int shortest = -1, shortest_len = min_segment;
    for (std::size_t s = 0; s <= bounds.size(); ++s) {
      const int b0 = s == 0 ? 0 : bounds[s - 1];
      const int b1 = s == bounds.size() ? ni : bounds[s];
      if (b1 - b0 < shortest_len) {
        shortest = static_cast<int>(s);
        shortest_len = b1 - b0;
      }
    }
    if (shortest < 0) break;
    std::size_t drop = 0;
    const auto s = static_cast<std::size_t>(shortest);
    if (s == 0) {
      drop = 0;
    } else if (s == bounds.size()) {
      drop = s - 1;
    } else {
      const RestPhase& left = out.rests[static_cast<std::size_t>(rest_of_boundary[s - 1])];
      const RestPhase& right = out.rests[static_cast<std::size_t>(rest_of_boundary[s])];
      drop = (left.end - left.begin) < (right.end - right.begin) ? s - 1 : s;
    }
    bounds.erase(bounds.begin() + static_cast<std::ptrdiff_t>(drop));
    rest_of_boundary.erase(rest_of_boundary.begin() + static_cast<std::ptrdiff_t>(drop));
    ++out.stats.merged_segments;
  }
  for (int r : rest_of_boundary) out.rests[static_cast<std::size_t>(r)].boundary = true;
  out.boundaries = bounds;

  int begin = 0;
  for (std::size_t s = 0; s <= bounds.size(); ++s) {
    const int end = s == bounds.size() ? ni : bounds[s];
    out.segments.push_back({begin, end, sample_time(demo, begin), sample_time(demo, end)});
    begin = end;
  }
  out.status = bounds.empty() ? SegmentationStatus::kNoBoundary : SegmentationStatus::kOk;
  return out;
}

core::Json to_json(const Segmentation& seg) {
  core::Json j;
  j["demonstration"] = seg.demonstration;
  j["task"] = seg.task;
  j["status"] = to_string(seg.status);
  j["rate_hz"] = seg.rate_hz;
  j["num_samples"] = seg.num_samples;
  j["segment_count"] = seg.segment_count();
  core::Json segments = core::Json::array();
  for (const Segment& s : seg.segments)
    segments.push_back(
        {{"begin", s.begin}, {"end", s.end}, {"begin_s", s.begin_s}, {"end_s", s.end_s}});
  j["segments"] = segments;
  j["boundaries"] = seg.boundaries;
  core::Json rests = core::Json::array();
  for (const RestPhase& r : seg.rests)
    rests.push_back({{"begin", r.begin},
                     {"end", r.end},
                     {"calm_end", r.calm_end},
                     {"interior", r.interior},
                     {"boundary", r.boundary}});
  j["rests"] = rests;
  core::Json signals = core::Json::array();
  for (const ActivitySignal& s : seg.signals) {
    core::Json speed = core::Json::array(), normalised = core::Json::array();
    for (std::size_t k = 0; k < s.speed.size(); ++k) {
      speed.push_back(s.known[k] ? core::Json(s.speed[k]) : core::Json(nullptr));
      normalised.push_back(s.known[k] ? core::Json(s.normalised[k]) : core::Json(nullptr));
    }
    signals.push_back({{"name", s.name},
                       {"unit", s.unit},
                       {"enter", s.thresholds.enter},
                       {"leave", s.thresholds.leave},
                       {"speed", speed},
                       {"normalised", normalised}});
  }
  j["signals"] = signals;
  j["activity"] = seg.activity;
  std::vector<int> rest_raw(seg.rest_raw.begin(), seg.rest_raw.end());
  std::vector<int> rest(seg.rest.begin(), seg.rest.end());
  j["rest_raw"] = rest_raw;
  j["rest"] = rest;
  j["stats"] = {{"rest_phases", seg.stats.rest_phases},
                {"short_rests_ignored", seg.stats.short_rests_ignored},
                {"merged_segments", seg.stats.merged_segments},
                {"unknown_samples", seg.stats.unknown_samples}};
  j["options"] = seg.options.to_json();
  return j;
}

}  // namespace dexpbd::segmentation
