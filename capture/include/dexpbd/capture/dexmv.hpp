// Import of a DexMV recording (Qin et al. 2022, "DexMV: Imitation Learning for Dexterous
// Manipulation from Human Videos", ECCV): per video frame N, 21 hand keypoints
// `hand_pose/joints_N.npy` in the hand camera and the object pose `object_pose/N.npy` in the
// object camera. Conventions found in the shipped recording: docs/dexmv.md.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>

#include "dexpbd/capture/demonstration.hpp"

namespace dexpbd::capture {

/// Which frame becomes the demonstration's world W.
enum class DexmvWorldFrame {
  kHandCamera,  ///< W = the hand camera frame C, as the keypoints are given.
  /// W = a table frame estimated from the object at rest: origin at the bottom centre of the
  /// object, z along the object's mean vertical axis over the first `rest_frames` samples
  /// (upwards), x the camera's x projected onto the table plane.
  kTable,
};

/// The extrinsic published with the recording (dexmv-sim examples/visualize_retargeting.py,
/// `hand_cam_to_object_cam`, inverted there before it is applied to the object poses): returns
/// X_ObjcamC, so that X_CObjcam = X_ObjcamC.inverse() maps object-camera poses into the hand
/// camera C.
Eigen::Isometry3d dexmv_published_camera_extrinsic();

struct DexmvImportOptions {
  double rate_hz = 30.0;  ///< video rate; not stated by the source (about 30 Hz)
  std::string object_id = "006_mustard_bottle";
  std::string object_name = "mustard_bottle";
  /// datasets/objects folder holding `object_id` (its full mesh gives the contact geometry).
  /// Required.
  std::filesystem::path objects_root;
  /// Pose of the object camera in the hand camera C (the object files are in the object camera).
  Eigen::Isometry3d X_CObjcam = dexmv_published_camera_extrinsic().inverse();
  DexmvWorldFrame world = DexmvWorldFrame::kTable;
  int rest_frames = 10;  ///< samples at the start during which the object rests (kTable)
  /// Contacts: finger segments are capsules along the keypoint chains with this radius [m].
  double finger_radius = 0.008;
  double contact_threshold = 0.005;  ///< record a contact when the distance is below [m]
};

/// Reads `dir/hand_pose/joints_N.npy` and `dir/object_pose/N.npy` (N the frame number, sorted
/// numerically; a sample per hand frame, paired with the object file of the same number) and
/// builds a Demonstration: one HandTrack with measured_frames "wrist", "thumb_tip",
/// "index_tip", "middle_tip", "ring_tip", "little_tip" (no joint angles: q and q_valid empty), one
/// ObjectTrack (X_WO of the object library's mesh frame: the source's YCB-Video model frame,
/// centred on the scan's bounding box, is shifted to it), and the contacts, sorted by sample: a =
/// "<side>.<finger>_<segment>" (e.g. "right.index_distal"; thumb segments
/// metacarpal/proximal/distal, fingers proximal/middle/distal), b = object_name. The hand side
/// ("right"/"left") and the finger order are determined from the keypoint geometry. Throws
/// InputError naming the file for a missing folder, a malformed .npy, keypoints that are not (21,
/// 3), poses that are not (3, 4) with a proper rotation, a hand frame without an object file, a
/// frame-number gap, an unknown object id, or non-positive options.
Demonstration import_dexmv(const std::filesystem::path& dir, const DexmvImportOptions& options);

}  // namespace dexpbd::capture
