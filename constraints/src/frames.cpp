// Frames of the learning problem (constraints/frames.hpp).
#include "dexpbd/constraints/frames.hpp"

#include <algorithm>

#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {

namespace {

const char* kind_name(FrameRef::Kind kind) {
  switch (kind) {
    case FrameRef::Kind::kWorld:
      return "world";
    case FrameRef::Kind::kHand:
      return "hand";
    case FrameRef::Kind::kObject:
      return "object";
    case FrameRef::Kind::kContact:
      return "contact";
  }
  return "world";
}

// "right.index_distal" -> {"right", "index_distal"}; no dot -> {name, ""}.
std::pair<std::string, std::string> split_model(const std::string& model) {
  const auto dot = model.find('.');
  if (dot == std::string::npos) return {model, ""};
  return {model.substr(0, dot), model.substr(dot + 1)};
}

}  // namespace

std::string FrameRef::id() const {
  std::string s;
  switch (kind) {
    case Kind::kWorld:
      s = "world";
      break;
    case Kind::kHand:
    case Kind::kObject:
      s = model + "/" + frame;
      break;
    case Kind::kContact:
      s = model + "<>" + frame;
      break;
  }
  return start ? "start:" + s : s;
}

FrameRef FrameRef::moving() const {
  FrameRef f = *this;
  f.start = false;
  return f;
}

core::Json to_json(const FrameRef& f) {
  core::Json j = {{"kind", kind_name(f.kind)}, {"id", f.id()}};
  if (f.kind != FrameRef::Kind::kWorld) {
    j["model"] = f.model;
    j["frame"] = f.frame;
  }
  if (f.kind == FrameRef::Kind::kContact) j["X_MF"] = core::pose_to_json(f.X_MF);
  j["start"] = f.start;
  return j;
}

FrameRef frame_from_json(const core::Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a frame object {kind, model, frame, ...}");
  FrameRef f;
  const std::string kind = core::require_string(j, "kind", where);
  if (kind == "world") {
    f.kind = FrameRef::Kind::kWorld;
  } else if (kind == "hand") {
    f.kind = FrameRef::Kind::kHand;
  } else if (kind == "object") {
    f.kind = FrameRef::Kind::kObject;
  } else if (kind == "contact") {
    f.kind = FrameRef::Kind::kContact;
  } else {
    throw InputError(
        where + ".kind",
        "expected \"world\", \"hand\", \"object\" or \"contact\", got \"" + kind + "\"");
  }
  if (f.kind != FrameRef::Kind::kWorld) {
    f.model = core::require_string(j, "model", where);
    f.frame = core::require_string(j, "frame", where);
  }
  if (f.kind == FrameRef::Kind::kContact) {
    f.X_MF = core::pose_from_json(core::require_field(j, "X_MF", where), where + ".X_MF");
  }
  if (j.contains("start")) {
    if (!j["start"].is_boolean()) throw InputError(where + ".start", "expected true or false");
    f.start = j["start"].get<bool>();
  }
  if (j.contains("id") && (!j["id"].is_string() || j["id"].get<std::string>() != f.id())) {
    throw InputError(where + ".id", "does not match the frame (expected \"" + f.id() + "\")");
  }
  return f;
}

FrameEvaluator::FrameEvaluator(const capture::Demonstration& demo, core::ObjectLibrary& objects)
    : demo_(demo), objects_(objects) {
  for (const capture::HandTrack& h : demo.hands) hands_[h.name] = capture::hand_frames(h);
}

const capture::FrameTrack& FrameEvaluator::cached(const FrameRef& frame) const {
  // A contact frame's id names the contact, not where on the model it sits: the same contact
  // gets another offset X_MF in every segment (the mean contact point moves as an object
  // tips), so the offset is part of the key, exactly (its bytes: this is on the learner's
  // per-sample path, no formatting).
  std::string key = frame.moving().id();
  if (frame.kind == FrameRef::Kind::kContact) {
    const Eigen::Matrix4d& m = frame.X_MF.matrix();
    key.append(reinterpret_cast<const char*>(m.data()), sizeof(double) * m.size());
  }
  if (const auto it = cache_.find(key); it != cache_.end()) return it->second;
  return cache_[key] = track(frame);
}

capture::FrameTrack FrameEvaluator::track(const FrameRef& f) const {
  const std::size_t n = demo_.num_samples();
  const std::string where = demo_.name + ": frame " + f.id();
  capture::FrameTrack out;
  // Pose of a model (hand link, object origin, table top) per sample.
  const auto model_track = [&](const std::string& model, const std::string& sub) {
    if (const capture::ObjectTrack* o = demo_.find_object(model)) {
      capture::FrameTrack t{o->X_WO, o->valid};
      if (!sub.empty() && sub != "origin") {
        const Eigen::Isometry3d X_OF = objects_.get(o->object_id)->frame(sub).X_OF;
        for (Eigen::Isometry3d& X : t.X_WF) X = X * X_OF;
      }
      return t;
    }
    if (model == "table") {
      if (!demo_.table) throw InputError(where, "the demonstration has no table");
      return capture::FrameTrack{std::vector<Eigen::Isometry3d>(n, demo_.table->X_WT),
                                 std::vector<char>(n, 1)};
    }
    const auto [hand, link] = split_model(model);
    const auto h = hands_.find(hand);
    if (h == hands_.end()) {
      throw InputError(where, "no hand, object or table named '" + model + "'");
    }
    const std::string name = sub.empty() ? link : sub;
    auto fr = h->second.find(name);
    if (fr == h->second.end() && sub.empty()) {
      // A keypoint recording (DexMV) measures fingertip and wrist poses, not links: the distal
      // phalanx moves rigidly with its fingertip frame, the palm with the wrist.
      const auto distal = link.rfind("_distal");
      if (distal != std::string::npos && distal + 7 == link.size()) {
        fr = h->second.find(link.substr(0, distal) + "_tip");
      } else if (link == "palm") {
        fr = h->second.find("wrist");
      }
    }
    if (fr == h->second.end()) {
      throw InputError(where, "hand '" + hand + "' has no frame '" + name + "'");
    }
    return fr->second;
  };
  switch (f.kind) {
    case FrameRef::Kind::kWorld:
      out.X_WF.assign(n, Eigen::Isometry3d::Identity());
      out.valid.assign(n, 1);
      break;
    case FrameRef::Kind::kHand: {
      if (hands_.find(f.model) == hands_.end())
        throw InputError(where, "no hand '" + f.model + "'");
      out = model_track(f.model, f.frame);
      break;
    }
    case FrameRef::Kind::kObject:
      if (demo_.find_object(f.model) == nullptr) {
        throw InputError(where, "no object '" + f.model + "'");
      }
      out = model_track(f.model, f.frame);
      break;
    case FrameRef::Kind::kContact:
      out = model_track(f.model, "");
      for (Eigen::Isometry3d& X : out.X_WF) X = X * f.X_MF;
      break;
  }
  return out;
}

bool FrameEvaluator::pose_in_segment(const FrameRef& frame, int segment_begin, int k,
                                     Eigen::Isometry3d& X_WF) const {
  const capture::FrameTrack& t = cached(frame);
  int at = k;
  if (frame.start) {
    at = segment_begin;
    while (at <= k && !t.valid[static_cast<std::size_t>(at)]) ++at;
    if (at > k) return false;
  }
  if (at < 0 || at >= static_cast<int>(t.valid.size()) || !t.valid[static_cast<std::size_t>(at)]) {
    return false;
  }
  X_WF = t.X_WF[static_cast<std::size_t>(at)];
  return true;
}

std::vector<std::string> constrained_hand_frames(const capture::HandTrack& hand) {
  static const std::vector<std::string> kFrames = {"wrist",      "thumb_tip", "index_tip",
                                                   "middle_tip", "ring_tip",  "little_tip"};
  const auto frames = capture::hand_frames(hand);
  std::vector<std::string> out;
  for (const std::string& f : kFrames) {
    if (frames.count(f)) out.push_back(f);
  }
  return out;
}

std::vector<SegmentContact> segment_contacts(const std::vector<FrameEvaluator>& demos,
                                             const SegmentSamples& segment,
                                             const ContactFrameOptions& options,
                                             std::set<std::string>* without_frames) {
  DEXPBD_DEMAND(segment.begin.size() == demos.size() && segment.end.size() == demos.size(),
                "one sample range per demonstration");
  struct Accumulator {
    int samples = 0;
    int located = 0;  // samples where both contact frames are known
    bool frameless = false;
    Eigen::Vector3d p_A = Eigen::Vector3d::Zero();  // closest point on a, in a's frame (sum)
    Eigen::Vector3d p_B = Eigen::Vector3d::Zero();  // closest point on b, in b's frame (sum)
  };
  std::map<std::pair<std::string, std::string>, Accumulator> pairs;
  long total = 0;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const FrameEvaluator& e = demos[d];
    const capture::Demonstration& demo = e.demonstration();
    const int begin = segment.begin[d], end = segment.end[d];
    total += end - begin;
    // Contacts are sorted by sample: find the range of the segment.
    const auto lo =
        std::lower_bound(demo.contacts.begin(), demo.contacts.end(), begin,
                         [](const capture::ContactSample& c, int s) { return c.sample < s; });
    for (auto it = lo; it != demo.contacts.end() && it->sample < end; ++it) {
      FrameRef a{FrameRef::Kind::kContact, it->a, it->b, Eigen::Isometry3d::Identity(), false};
      FrameRef b{FrameRef::Kind::kContact, it->b, it->a, Eigen::Isometry3d::Identity(), false};
      Eigen::Isometry3d X_WA, X_WB;
      Accumulator& acc = pairs[{it->a, it->b}];
      ++acc.samples;
      bool known = false;
      try {
        known = e.pose_in_segment(a, begin, it->sample, X_WA) &&
                e.pose_in_segment(b, begin, it->sample, X_WB);
      } catch (const InputError&) {
        // A hand link without a frame (keypoint recordings measure fingertips and the wrist
        // only): the contact counts, but gets no contact frames.
        acc.frameless = true;
        continue;
      }
      if (!known) continue;  // a model's pose is not known at this sample
      ++acc.located;
      acc.p_A += X_WA.inverse() * it->p_WA;
      acc.p_B += X_WB.inverse() * it->p_WB;
    }
  }
  std::vector<SegmentContact> out;
  if (total <= 0) return out;
  for (const auto& [ab, acc] : pairs) {
    const double fraction = static_cast<double>(acc.samples) / static_cast<double>(total);
    if (fraction + 1e-12 < options.min_fraction) continue;
    SegmentContact c;
    c.a = ab.first;
    c.b = ab.second;
    c.fraction = fraction;
    c.has_frames = !acc.frameless && acc.located > 0;
    if (!c.has_frames && without_frames != nullptr) without_frames->insert(c.a + "<>" + c.b);
    c.a_b = FrameRef{FrameRef::Kind::kContact, c.a, c.b, Eigen::Isometry3d::Identity(), false};
    c.b_a = FrameRef{FrameRef::Kind::kContact, c.b, c.a, Eigen::Isometry3d::Identity(), false};
    if (c.has_frames) {
      c.a_b.X_MF.translation() = acc.p_A / acc.located;
      c.b_a.X_MF.translation() = acc.p_B / acc.located;
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace dexpbd::constraints
