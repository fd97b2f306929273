// The frames task constraints relate (issue 4, seed 003 section 4.1): fingertips and wrists of the
// demonstrator's hands, the labelled frames of the objects, contact frames a<>b for every contact
// held through a segment, the world, and the "start" copy of each frame (its pose at the
// segment's beginning). A FrameRef names a frame; frame_track evaluates it on a demonstration.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/object.hpp"

namespace dexpbd::constraints {

struct FrameRef {
  enum class Kind {
    kWorld,   ///< the world (table) frame W
    kHand,    ///< a frame of a demonstrator's hand: model = hand name, frame = hand frame
    kObject,  ///< a labelled object frame: model = object instance, frame = label or "origin"
    /// a<>b: the point of a's surface closest to b during the segment, fixed in a's frame, with
    /// a's orientation. model = a (a hand link "right.index_distal", an object, "table"),
    /// frame = b; X_MF = the contact frame in a's frame (hand link frame, object frame O, or
    /// the table's top frame T).
    kContact,
  };
  Kind kind = Kind::kWorld;
  std::string model;
  std::string frame;
  Eigen::Isometry3d X_MF = Eigen::Isometry3d::Identity();
  /// The frame's pose at the segment's first sample, held through the segment.
  bool start = false;

  /// Stable name: "world", "right/index_tip", "spoon/com", "right.index_distal<>spoon",
  /// with "start:" prepended for start frames.
  std::string id() const;
  /// The same frame without the start flag.
  FrameRef moving() const;
};

core::Json to_json(const FrameRef& frame);
/// InputError naming `where` on malformed input.
FrameRef frame_from_json(const core::Json& j, const std::string& where);

/// Frames of a demonstration computed once (hand frames through the hand model, object models).
class FrameEvaluator {
 public:
  /// Object models come from `objects` (their labelled frames).
  FrameEvaluator(const capture::Demonstration& demo, core::ObjectLibrary& objects);

  /// World pose of a moving frame at every sample (valid where its inputs were measured).
  /// `start` is ignored (see pose_in_segment). InputError for an unknown hand, hand frame,
  /// object, label or contact model.
  capture::FrameTrack track(const FrameRef& frame) const;
  /// The frame's pose at sample k within the segment beginning at `segment_begin`: for a start
  /// frame its pose at the first valid sample at or after segment_begin, otherwise at k.
  /// Returns false when it is not known there.
  bool pose_in_segment(const FrameRef& frame, int segment_begin, int k,
                       Eigen::Isometry3d& X_WF) const;

  const capture::Demonstration& demonstration() const { return demo_; }

  /// The moving frame's track, computed on first use and cached (the start flag is ignored;
  /// contact frames are cached per offset X_MF).
  /// Not thread-safe on first use; once every frame was asked for, concurrent calls only read.
  const capture::FrameTrack& cached(const FrameRef& frame) const;

 private:
  const capture::Demonstration& demo_;
  core::ObjectLibrary& objects_;
  std::map<std::string, std::map<std::string, capture::FrameTrack>> hands_;  // hand -> frames
  mutable std::map<std::string, capture::FrameTrack> cache_;  // moving frame id (+ X_MF)
};

/// The frames of one hand that constraints use: its fingertips and wrist (those it has).
std::vector<std::string> constrained_hand_frames(const capture::HandTrack& hand);

struct ContactFrameOptions {
  /// A contact takes part when measured in at least this fraction of the segment's samples
  /// (over all demonstrations).
  double min_fraction = 0.95;
};

/// One contact between two models held through a segment, with its two contact frames.
struct SegmentContact {
  std::string a, b;
  double fraction = 0.0;  ///< of the segment's samples (all demonstrations) in contact
  FrameRef a_b;           ///< a<>b
  FrameRef b_a;           ///< b<>a
  /// False when a model of the contact has no frame (a keypoint hand's link): a_b and b_a are
  /// then not usable.
  bool has_frames = true;
};

/// A segment of each demonstration: [begin, end) sample indices, one range per demonstration.
struct SegmentSamples {
  std::vector<int> begin, end;
};

/// The contacts of a segment across demonstrations (ContactSample pairs counted per sample; a
/// pair (a, b) and (b, a) is the same contact, kept in the order the importer wrote it). Contact
/// frame origins: the mean over all contact samples of the closest point on a (resp. b), in a's
/// (resp. b's) frame. Sorted by (a, b). A contact of a hand link that has no frame (keypoint
/// recordings measure only fingertips and the wrist; distal phalanges and the palm use those)
/// gets no contact frames; it is named in `without_frames` when given.
std::vector<SegmentContact> segment_contacts(const std::vector<FrameEvaluator>& demos,
                                             const SegmentSamples& segment,
                                             const ContactFrameOptions& options = {},
                                             std::set<std::string>* without_frames = nullptr);

}  // namespace dexpbd::constraints
