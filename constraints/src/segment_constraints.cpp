// Contact, configuration and force constraints (constraints/segment_constraints.hpp).
#include "dexpbd/constraints/segment_constraints.hpp"

#include <algorithm>
#include <map>

#include "dexpbd/constraints/region_fit.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {

std::string ContactConstraint::id() const { return "contact(" + a + ", " + b + ")"; }
std::string ConfigurationConstraint::id() const { return "configuration(" + hand + ")"; }
std::string ForceConstraint::id() const { return "force(" + hand + "." + channel + ")"; }

bool ConfigurationConstraint::satisfied(const Eigen::VectorXd& q) const {
  return q.size() == lower.size() && (q.array() >= lower.array()).all() &&
         (q.array() <= upper.array()).all();
}

namespace {

// Samples of demonstration d the constraint uses: the whole segment, or its last sample.
std::pair<int, int> sample_range(const SegmentSamples& segment, std::size_t d,
                                 SampleSelection selection) {
  const int begin = segment.begin[d], end = segment.end[d];
  if (selection == SampleSelection::kEndSamples && end > begin) return {end - 1, end};
  return {begin, end};
}

}  // namespace

SegmentConstraints generate_segment_constraints(const std::vector<FrameEvaluator>& demos,
                                                const SegmentSamples& segment,
                                                const SegmentConstraintOptions& options) {
  DEXPBD_DEMAND(segment.begin.size() == demos.size() && segment.end.size() == demos.size(),
                "one sample range per demonstration");
  SegmentConstraints out;

  // Contacts: the pairs held through the segment, their normals in b's frame.
  for (const SegmentContact& held : segment_contacts(demos, segment, options.contacts)) {
    ContactConstraint c;
    c.a = held.a;
    c.b = held.b;
    c.threshold = options.contact_threshold;
    const FrameRef b_frame{FrameRef::Kind::kContact, held.b, held.a, Eigen::Isometry3d::Identity(),
                           false};
    std::vector<Eigen::Vector3d> normals;
    for (std::size_t d = 0; d < demos.size(); ++d) {
      const auto [begin, end] = sample_range(segment, d, options.selection);
      for (const capture::ContactSample& s : demos[d].demonstration().contacts) {
        if (s.sample < begin || s.sample >= end || s.a != c.a || s.b != c.b) continue;
        Eigen::Isometry3d X_WB;
        bool known = false;
        try {
          known = demos[d].pose_in_segment(b_frame, segment.begin[d], s.sample, X_WB);
        } catch (const InputError&) {
          known = false;  // b is a keypoint hand's link without a frame: no normal in its frame
        }
        if (!known) continue;
        normals.push_back(X_WB.linear().transpose() * s.nhat_BA_W);
      }
    }
    if (normals.empty()) continue;
    c.normal_region = fit_region(RegionType::kBox, normals);
    c.samples = static_cast<int>(normals.size());
    out.contacts.push_back(std::move(c));
  }

  for (const capture::HandTrack& h : demos.front().demonstration().hands) {
    // Configuration: the hypercube of the joint angles.
    ConfigurationConstraint q;
    q.hand = h.name;
    ForceConstraint force_template;
    force_template.hand = h.name;
    std::map<std::string, std::vector<double>> forces;  // channel -> values
    std::map<std::string, int> loaded;                  // channel -> samples above min
    long force_samples = 0;
    for (std::size_t d = 0; d < demos.size(); ++d) {
      const capture::HandTrack* hd = demos[d].demonstration().find_hand(h.name);
      if (hd == nullptr) continue;
      const auto [begin, end] = sample_range(segment, d, options.selection);
      for (int k = begin; k < end; ++k) {
        const auto s = static_cast<std::size_t>(k);
        if (!hd->q.empty() && hd->q_valid[s]) {
          if (q.samples == 0) {
            q.lower = q.upper = hd->q[s];
          } else {
            q.lower = q.lower.cwiseMin(hd->q[s]);
            q.upper = q.upper.cwiseMax(hd->q[s]);
          }
          ++q.samples;
        }
        if (!hd->forces.empty() && hd->forces_valid[s]) {
          ++force_samples;
          for (std::size_t c = 0; c < hd->force_channels.size(); ++c) {
            const double f = hd->forces[s](static_cast<Eigen::Index>(c));
            forces[hd->force_channels[c]].push_back(f);
            if (f > options.min_force_newtons) ++loaded[hd->force_channels[c]];
          }
        }
      }
    }
    if (q.samples > 0) out.configurations.push_back(std::move(q));
    for (const auto& [channel, values] : forces) {
      const double fraction =
          static_cast<double>(loaded[channel]) / static_cast<double>(std::max(1L, force_samples));
      if (fraction + 1e-12 < options.min_force_fraction) continue;
      ForceConstraint f = force_template;
      f.channel = channel;
      const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      f.min_newtons = *lo;
      f.max_newtons = *hi;
      f.samples = static_cast<int>(values.size());
      out.forces.push_back(std::move(f));
    }
  }
  return out;
}

}  // namespace dexpbd::constraints
