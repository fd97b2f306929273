#include "dexpbd/capture/dexmv.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dexpbd/capture/contacts.hpp"
#include "dexpbd/capture/npy.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"

namespace dexpbd::capture {
namespace {

namespace fs = std::filesystem;

constexpr int kNumKeypoints = 21;
constexpr double kRotationTolerance = 0.05;
constexpr double kMinBone = 0.002;     // [m]; adult phalanges 1.5-5 cm
constexpr double kMinPalmSpan = 0.02;  // [m]; adult: bases 3.7-9 cm from the wrist, 6+ cm apart
constexpr int kNumFingers = 5;
// Finger names in dexpbd's order and their three segments (keypoint k -> k+1 of a chain).
constexpr std::array<std::string_view, kNumFingers> kFingers = {"thumb", "index", "middle", "ring",
                                                                "little"};
constexpr std::array<std::string_view, 3> kThumbSegments = {"metacarpal", "proximal", "distal"};
constexpr std::array<std::string_view, 3> kFingerSegments = {"proximal", "middle", "distal"};

using Keypoints = std::array<Eigen::Vector3d, kNumKeypoints>;

// Files named <prefix><N>.npy in `folder`, keyed by N. Names that do not match are ignored.
std::map<int, fs::path> numbered_files(const fs::path& folder, const std::string& prefix) {
  if (!fs::is_directory(folder)) {
    throw InputError(folder.string(),
                     "folder not found (a DexMV recording has hand_pose/ and "
                     "object_pose/)");
  }
  std::map<int, fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".npy" || name.rfind(prefix, 0) != 0) continue;
    const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - 4);
    if (number.empty() || number.size() > 9 ||
        !std::all_of(number.begin(), number.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    files[std::stoi(number)] = entry.path();
  }
  return files;
}

Keypoints read_keypoints(const fs::path& path) {
  const NpyArray a = read_npy(path);
  if (a.shape != std::vector<std::size_t>{kNumKeypoints, 3}) {
    throw InputError(path.string(), "expected hand keypoints of shape (21, 3)");
  }
  Keypoints k;
  for (int i = 0; i < kNumKeypoints; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double v = a.at(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
      if (!std::isfinite(v)) {
        throw InputError(path.string(), "keypoint " + std::to_string(i) + " is not finite");
      }
      k[static_cast<std::size_t>(i)][j] = v;
    }
  }
  return k;
}

// The rotation closest to R in the Frobenius norm (polar decomposition through the SVD).
// Precondition: det(R) > 0.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& R) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

Eigen::Isometry3d read_pose(const fs::path& path) {
  const NpyArray a = read_npy(path);
  if (a.shape != std::vector<std::size_t>{3, 4}) {
    throw InputError(path.string(), "expected an object pose [R|t] of shape (3, 4)");
  }
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) R(static_cast<int>(i), static_cast<int>(j)) = a.at(i, j);
    p[static_cast<int>(i)] = a.at(i, 3);
  }
  if (!R.allFinite() || !p.allFinite()) throw InputError(path.string(), "pose is not finite");
  // The estimator's rotations deviate from orthonormal by up to ~0.01 (the shipped recording:
  // |R^T R - I| <= 0.012); they are projected onto SO(3). Anything further off is rejected.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > kRotationTolerance ||
      R.determinant() < 0.0) {
    throw InputError(path.string(), "R of [R|t] is not a proper rotation (|R^T R - I| > " +
                                        std::to_string(kRotationTolerance) + " or det < 0)");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = nearest_rotation(R);
  X.translation() = p;
  return X;
}

// chain[f] = the source chain (0..4, keypoints 1+4c .. 4+4c) of dexpbd finger f. The thumb's
// base (CMC) lies far from the four MCPs, which sit in a row across the palm: the thumb is the
// chain whose base is farthest from its nearest neighbour. The two ends of the row are the
// farthest-apart pair of MCPs; the end nearer the thumb is the index, and the others follow by
// their distance from the index MCP (middle, ring, little). The thumb CMC is about equally far
// from the middle and ring MCPs, so it cannot order those two itself.
std::array<int, kNumFingers> finger_order(const std::vector<Keypoints>& frames) {
  std::array<Eigen::Vector3d, kNumFingers> base;
  base.fill(Eigen::Vector3d::Zero());
  for (const Keypoints& k : frames) {
    for (int c = 0; c < kNumFingers; ++c) base[static_cast<std::size_t>(c)] += k[1 + 4 * c] - k[0];
  }
  const auto dist = [&](int a, int b) {
    return (base[static_cast<std::size_t>(a)] - base[static_cast<std::size_t>(b)]).norm();
  };
  int thumb = 0;
  double best = -1.0;
  for (int c = 0; c < kNumFingers; ++c) {
    double nearest = std::numeric_limits<double>::infinity();
    for (int d = 0; d < kNumFingers; ++d) {
      if (d != c) nearest = std::min(nearest, dist(c, d));
    }
    if (nearest > best) {
      best = nearest;
      thumb = c;
    }
  }
  std::vector<int> row;
  for (int c = 0; c < kNumFingers; ++c) {
    if (c != thumb) row.push_back(c);
  }
  int end_a = row[0], end_b = row[1];
  for (const int a : row) {
    for (const int b : row) {
      if (dist(a, b) > dist(end_a, end_b)) {
        end_a = a;
        end_b = b;
      }
    }
  }
  const int index = dist(end_a, thumb) < dist(end_b, thumb) ? end_a : end_b;
  std::sort(row.begin(), row.end(), [&](int a, int b) { return dist(a, index) < dist(b, index); });
  return {thumb, row[0], row[1], row[2], row[3]};
}

const Eigen::Vector3d& keypoint(const Keypoints& k, const std::array<int, kNumFingers>& chain,
                                int finger, int joint) {
  return k[static_cast<std::size_t>(1 + 4 * chain[static_cast<std::size_t>(finger)] + joint)];
}

// u = wrist -> middle MCP, v = little MCP -> index MCP. For a right hand u x v points out of the
// back of the hand, and fingers flex to the palmar side: the fingertips lie on the -(u x v) side.
Eigen::Vector3d across_normal(const Keypoints& k, const std::array<int, kNumFingers>& chain) {
  const Eigen::Vector3d u = keypoint(k, chain, 2, 0) - k[0];
  const Eigen::Vector3d v = keypoint(k, chain, 1, 0) - keypoint(k, chain, 4, 0);
  return u.cross(v);
}

core::HandSide hand_side(const std::vector<Keypoints>& frames,
                         const std::array<int, kNumFingers>& chain) {
  double score = 0.0;
  for (const Keypoints& k : frames) {
    const Eigen::Vector3d n = across_normal(k, chain);
    for (int f = 1; f < kNumFingers; ++f) {
      score += (keypoint(k, chain, f, 3) - keypoint(k, chain, f, 0)).dot(n);
    }
  }
  return score < 0.0 ? core::HandSide::kRight : core::HandSide::kLeft;
}

// Frame with x along `x_dir` and z as close to `z_hint` as orthogonality allows.
Eigen::Matrix3d frame_from(const Eigen::Vector3d& x_dir, const Eigen::Vector3d& z_hint) {
  const Eigen::Vector3d x = x_dir.normalized();
  Eigen::Vector3d z = z_hint - z_hint.dot(x) * x;
  if (z.norm() < 1e-9) z = x.unitOrthogonal();
  z.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

struct Segment {
  std::string name;  // "<finger>_<segment>"
  int finger = 0, joint = 0;
};

std::vector<Segment> finger_segments() {
  std::vector<Segment> segments;
  for (int f = 0; f < kNumFingers; ++f) {
    for (int j = 0; j < 3; ++j) {
      const std::string_view s = f == 0 ? kThumbSegments[static_cast<std::size_t>(j)]
                                        : kFingerSegments[static_cast<std::size_t>(j)];
      segments.push_back(
          {std::string(kFingers[static_cast<std::size_t>(f)]) + "_" + std::string(s), f, j});
    }
  }
  return segments;
}

// Table frame T in C from the object at rest in its first `rest_frames` samples: origin at the
// mean of its "bottom" frame, z along its mean long axis (O's z, up for an upright object),
// x the camera's x projected onto the table plane.
Eigen::Isometry3d table_frame(const std::vector<Eigen::Isometry3d>& X_CO,
                              const core::ObjectModel& object, std::size_t rest_frames) {
  const Eigen::Vector3d p_OBottom = object.frame("bottom").X_OF.translation();
  const std::size_t rest = std::min(X_CO.size(), rest_frames);
  Eigen::Vector3d p_CBottom = Eigen::Vector3d::Zero();
  Eigen::Vector3d z_C = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < rest; ++k) {
    p_CBottom += X_CO[k] * p_OBottom;
    z_C += X_CO[k].linear().col(2);
  }
  p_CBottom /= static_cast<double>(rest);
  const Eigen::Vector3d z_W = z_C.normalized();
  Eigen::Vector3d x_W = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z_W) * z_W;
  if (x_W.norm() < 1e-6) x_W = z_W.unitOrthogonal();
  x_W.normalize();
  Eigen::Isometry3d X_CW = Eigen::Isometry3d::Identity();
  X_CW.linear().col(0) = x_W;
  X_CW.linear().col(1) = z_W.cross(x_W);
  X_CW.linear().col(2) = z_W;
  X_CW.translation() = p_CBottom;
  return X_CW;
}

SourceFile source_file(const std::string& device, const fs::path& path) {
  SourceFile s;
  s.device = device;
  s.path = path.string();
  s.sha256 = sha256_file(path);
  s.bytes = static_cast<std::uint64_t>(fs::file_size(path));
  return s;
}

}  // namespace

Eigen::Isometry3d dexmv_published_camera_extrinsic() {
  Eigen::Matrix4d M;
  M << -0.0178, -0.7087, -0.7053, 0.4976,  //
      0.7386, 0.4662, -0.487, 0.3935,      //
      0.6739, -0.5296, 0.5151, 0.3154,     //
      0.0, 0.0, 0.0, 1.0;
  // Published to four digits: re-orthonormalise the rotation so the inverse is exact.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = nearest_rotation(M.topLeftCorner<3, 3>());
  X.translation() = M.topRightCorner<3, 1>();
  return X;
}

Demonstration import_dexmv(const fs::path& dir, const DexmvImportOptions& options) {
  if (!(options.rate_hz > 0.0) || !(options.finger_radius > 0.0) ||
      !(options.contact_threshold >= 0.0) || options.rest_frames < 1) {
    throw InputError(dir.string(),
                     "DexmvImportOptions: rate_hz, finger_radius must be > 0, "
                     "contact_threshold >= 0, rest_frames >= 1");
  }
  if (options.objects_root.empty()) {
    throw InputError(dir.string(),
                     "DexmvImportOptions::objects_root is empty (give the "
                     "datasets/objects folder)");
  }
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "DexMV recording folder not found");
  const std::map<int, fs::path> hand_files = numbered_files(dir / "hand_pose", "joints_");
  const std::map<int, fs::path> object_files = numbered_files(dir / "object_pose", "");
  if (hand_files.empty()) {
    throw InputError((dir / "hand_pose").string(), "no joints_N.npy files");
  }

  // One sample per hand frame, paired with the object file of the same frame number.
  std::vector<int> numbers;
  for (const auto& [n, path] : hand_files) {
    if (!numbers.empty() && n != numbers.back() + 1) {
      throw InputError(
          (dir / "hand_pose" / ("joints_" + std::to_string(numbers.back() + 1) + ".npy")).string(),
          "missing hand frame (frame numbers must be consecutive)");
    }
    if (!object_files.contains(n)) {
      throw InputError((dir / "object_pose" / (std::to_string(n) + ".npy")).string(),
                       "no object pose for hand frame " + std::to_string(n));
    }
    numbers.push_back(n);
  }
  const std::size_t num = numbers.size();

  std::vector<Keypoints> keypoints;
  std::vector<Eigen::Isometry3d> X_ObjcamOs;  // object frame Os of the source's model
  keypoints.reserve(num);
  X_ObjcamOs.reserve(num);
  for (const int n : numbers) {
    keypoints.push_back(read_keypoints(hand_files.at(n)));
    const Keypoints& k = keypoints.back();
    // Frames are built from the palm's spread; a collapsed hand has none.
    double reach = std::numeric_limits<double>::infinity(), spread = 0.0, bone = reach;
    for (int c = 0; c < kNumFingers; ++c) {
      reach = std::min(reach, (k[1 + 4 * c] - k[0]).norm());
      for (int j = 1; j < 4; ++j) bone = std::min(bone, (k[1 + 4 * c + j] - k[4 * c + j]).norm());
      for (int d = 0; d < c; ++d) spread = std::max(spread, (k[1 + 4 * c] - k[1 + 4 * d]).norm());
    }
    if (reach < kMinPalmSpan || spread < kMinPalmSpan || bone < kMinBone) {
      throw InputError(hand_files.at(n).string(),
                       "degenerate hand: the finger bases (keypoints 1, 5, 9, 13, 17) must lie at "
                       "least 2 cm from the wrist and span at least 2 cm, every phalanx at least "
                       "2 mm long");
    }
    X_ObjcamOs.push_back(read_pose(object_files.at(n)));
  }

  core::ObjectLibrary library(options.objects_root);
  const std::shared_ptr<const core::ObjectModel> object = library.get(options.object_id);

  // The source's model (YCB-Video) has its origin at the centre of the scan's bounding box;
  // our mesh keeps the scan's own origin (on the support plane). Same axes.
  const auto [lo, hi] = object->mesh->bounds();
  const Eigen::Isometry3d X_OsO(Eigen::Translation3d(-0.5 * (lo + hi)));

  std::vector<Eigen::Isometry3d> X_CO(num);
  for (std::size_t k = 0; k < num; ++k) X_CO[k] = options.X_CObjcam * X_ObjcamOs[k] * X_OsO;

  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Demonstration demo;
  if (options.world == DexmvWorldFrame::kTable) {
    X_WC = table_frame(X_CO, *object, static_cast<std::size_t>(options.rest_frames)).inverse();
    demo.table = core::SceneTable{};
  }

  const std::array<int, kNumFingers> chain = finger_order(keypoints);
  const core::HandSide side = hand_side(keypoints, chain);
  const double dorsal_sign = side == core::HandSide::kRight ? 1.0 : -1.0;

  demo.name = dir.filename().string();
  if (demo.name.empty()) demo.name = dir.parent_path().filename().string();
  demo.task = "relocate";
  demo.rate_hz = options.rate_hz;
  demo.t.resize(num);
  for (std::size_t k = 0; k < num; ++k) demo.t[k] = static_cast<double>(k) / options.rate_hz;

  HandTrack hand;
  hand.name = core::to_string(side);
  hand.hand.side = side;
  // No glove: every sample's joint angles are unmeasured (an empty vector, flag 0).
  // No joint angles were recorded: the q stream stays empty (HandTrack: "or both empty").
  hand.X_WWrist.resize(num);
  hand.wrist_valid.assign(num, 1);
  std::array<std::vector<Eigen::Isometry3d>, kNumFingers> tips;
  for (auto& v : tips) v.resize(num);
  std::vector<std::array<Eigen::Vector3d, kNumKeypoints>> p_W(num);
  for (std::size_t k = 0; k < num; ++k) {
    for (int i = 0; i < kNumKeypoints; ++i) {
      p_W[k][static_cast<std::size_t>(i)] = X_WC * keypoints[k][static_cast<std::size_t>(i)];
    }
    const Keypoints& kp = p_W[k];
    const Eigen::Vector3d dorsal = dorsal_sign * across_normal(kp, chain);
    Eigen::Isometry3d X_WWrist = Eigen::Isometry3d::Identity();
    X_WWrist.linear() = frame_from(keypoint(kp, chain, 2, 0) - kp[0], dorsal);
    X_WWrist.translation() = kp[0];
    hand.X_WWrist[k] = X_WWrist;
    for (int f = 0; f < kNumFingers; ++f) {
      Eigen::Isometry3d X_WTip = Eigen::Isometry3d::Identity();
      X_WTip.linear() = frame_from(keypoint(kp, chain, f, 3) - keypoint(kp, chain, f, 2), dorsal);
      X_WTip.translation() = keypoint(kp, chain, f, 3);
      tips[static_cast<std::size_t>(f)][k] = X_WTip;
    }
  }
  hand.measured_frames["wrist"] = hand.X_WWrist;
  for (int f = 0; f < kNumFingers; ++f) {
    hand.measured_frames[std::string(kFingers[static_cast<std::size_t>(f)]) + "_tip"] =
        tips[static_cast<std::size_t>(f)];
  }

  ObjectTrack track;
  track.name = options.object_name;
  track.object_id = options.object_id;
  track.X_WO.resize(num);
  for (std::size_t k = 0; k < num; ++k) track.X_WO[k] = X_WC * X_CO[k];
  track.valid.assign(num, 1);
  track.confidence.assign(num, 1.0);

  const core::WorldBody body =
      core::make_object_body(options.object_name, *object, Eigen::Isometry3d::Identity());
  const std::vector<Segment> segments = finger_segments();
  for (std::size_t k = 0; k < num; ++k) {
    for (const Segment& s : segments) {
      std::optional<ContactSample> c = capsule_body_contact(
          keypoint(p_W[k], chain, s.finger, s.joint),
          keypoint(p_W[k], chain, s.finger, s.joint + 1), options.finger_radius, body,
          track.X_WO[k], options.contact_threshold);
      if (!c) continue;
      c->sample = static_cast<int>(k);
      c->a = hand.name + "." + s.name;
      c->b = options.object_name;
      demo.contacts.push_back(std::move(*c));
    }
  }

  demo.hands.push_back(std::move(hand));
  demo.objects.push_back(std::move(track));

  for (const int n : numbers) {
    demo.provenance.push_back(source_file("dexmv_hand", hand_files.at(n)));
    demo.provenance.push_back(source_file("dexmv_object", object_files.at(n)));
  }
  std::string order;
  for (int f = 0; f < kNumFingers; ++f) {
    order += (f ? "," : "") + std::to_string(chain[static_cast<std::size_t>(f)]);
  }
  demo.import_report =
      core::Json{{"dexmv",
                  {{"hand_frames", num},
                   {"object_files", object_files.size()},
                   {"object_files_unused", object_files.size() - num},
                   {"first_frame", numbers.front()},
                   {"last_frame", numbers.back()},
                   {"hand_side", core::to_string(side)},
                   {"finger_chains_thumb_to_little", order},
                   {"world", options.world == DexmvWorldFrame::kTable ? "table" : "hand_camera"},
                   {"contacts", demo.contacts.size()}}}};
  return demo;
}

}  // namespace dexpbd::capture
