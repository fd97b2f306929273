// DexMV import: the .npy reader on hand-written files, and the shipped real recording
// datasets/demos/dexmv_relocate_mustard (docs/dexmv.md).
#include "dexpbd/capture/dexmv.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "dexpbd/capture/npy.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::capture {
namespace {

namespace fs = std::filesystem;

const fs::path kRecording = fs::path(DEXPBD_DATASETS_DIR) / "demos" / "dexmv_relocate_mustard";
const fs::path kObjects = fs::path(DEXPBD_DATASETS_DIR) / "objects";

fs::path temp_dir(const std::string& name) {
  // Per process: several build trees may run this test at the same time.
  const fs::path dir =
      fs::temp_directory_path() / ("dexpbd_dexmv_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A .npy file byte by byte: magic, version, little-endian header length, header padded with
// spaces and a newline to a multiple of 64 bytes, then the raw data.
std::string npy_bytes(int major, const std::string& dict, const std::string& data) {
  const std::size_t prefix = major == 1 ? 10 : 12;
  std::string header = dict;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const std::size_t n = header.size();
  out += static_cast<char>(n & 0xff);
  out += static_cast<char>((n >> 8) & 0xff);
  if (major != 1) {
    out += '\0';
    out += '\0';
  }
  return out + header + data;
}

template <typename T>
std::string raw(const std::vector<T>& values) {
  std::string s(values.size() * sizeof(T), '\0');
  std::memcpy(s.data(), values.data(), s.size());
  return s;
}

void write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

template <typename F>
void expect_input_error(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Npy, ReadsFloat32Version1) {
  const fs::path p = temp_dir("npy1") / "a.npy";
  write(p, npy_bytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }",
                     raw<float>({1.f, 2.f, 3.f, 4.f, 5.f, 6.5f})));
  const NpyArray a = read_npy(p);
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.at(0, 2), 3.0);
  EXPECT_EQ(a.at(1, 0), 4.0);
  EXPECT_EQ(a.at(1, 2), 6.5);
}

TEST(Npy, ReadsFloat64Version2AndOneDimensionalShape) {
  const fs::path p = temp_dir("npy2") / "b.npy";
  write(p, npy_bytes(2, "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
                     raw<double>({0.1, -2.0, 1e-300})));
  const NpyArray a = read_npy(p);
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{3}));
  EXPECT_EQ(a.data, (std::vector<double>{0.1, -2.0, 1e-300}));
}

TEST(Npy, RejectsWhatItCannotRead) {
  const fs::path dir = temp_dir("npy_bad");
  const std::string f8 = raw<double>({1.0, 2.0});
  const auto check = [&](const std::string& name, const std::string& bytes,
                         const std::string& needle) {
    write(dir / name, bytes);
    expect_input_error([&] { read_npy(dir / name); }, needle);
    expect_input_error([&] { read_npy(dir / name); }, name);  // names the file
  };
  check("fortran.npy", npy_bytes(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (2,), }", f8),
        "fortran_order");
  check("big.npy", npy_bytes(1, "{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }", f8),
        "'>f8'");
  check("int.npy", npy_bytes(1, "{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", f8),
        "dtype");
  check("pickle.npy", npy_bytes(1, "{'descr': '|O', 'fortran_order': False, 'shape': (), }", ""),
        "dtype");
  check("short.npy", npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", f8),
        "truncated");
  check("long.npy", npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", f8),
        "does not match");
  check("magic.npy", "NUMPY not really", "magic");
  check("version.npy",
        npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", f8)
            .replace(6, 1, std::string(1, '\x07')),
        "version 7");
  check("header.npy", npy_bytes(1, "{'descr': '<f8', 'fortran_order': False}", f8), "shape");
  expect_input_error([&] { read_npy(dir / "absent.npy"); }, "absent.npy");
}

// The recording imported once for all tests.
class DexmvRecording : public ::testing::Test {
 protected:
  static DexmvImportOptions options() {
    DexmvImportOptions o;
    o.objects_root = kObjects;
    return o;
  }
  static const Demonstration& demo() {
    static const Demonstration d = import_dexmv(kRecording, options());
    return d;
  }
  static std::vector<std::vector<Eigen::Vector3d>> raw_keypoints() {
    std::vector<std::vector<Eigen::Vector3d>> frames;
    for (int n = 1; n <= 122; ++n) {
      const NpyArray a =
          read_npy(kRecording / "hand_pose" / ("joints_" + std::to_string(n) + ".npy"));
      std::vector<Eigen::Vector3d> k(21);
      for (std::size_t i = 0; i < 21; ++i) k[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2)};
      frames.push_back(k);
    }
    return frames;
  }
  // Samples with a contact between segment `a` (any segment when empty) and the bottle.
  static std::set<int> contact_samples(const std::string& a = {}) {
    std::set<int> s;
    for (const ContactSample& c : demo().contacts) {
      if (a.empty() || c.a == a) s.insert(c.sample);
    }
    return s;
  }
};

TEST_F(DexmvRecording, ImportsEveryHandFrame) {
  const Demonstration& d = demo();
  ASSERT_EQ(d.num_samples(), 122u);
  EXPECT_DOUBLE_EQ(d.rate_hz, 30.0);
  EXPECT_NEAR(d.t[121], 121.0 / 30.0, 1e-12);
  ASSERT_EQ(d.hands.size(), 1u);
  const HandTrack& h = d.hands[0];
  EXPECT_EQ(h.name, "right");
  EXPECT_EQ(h.hand.side, core::HandSide::kRight);
  EXPECT_TRUE(h.q.empty());  // keypoints, no joint angles
  EXPECT_TRUE(h.q_valid.empty());
  EXPECT_EQ(h.wrist_valid, std::vector<char>(122, 1));
  for (const char* f :
       {"wrist", "thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"}) {
    ASSERT_TRUE(h.measured_frames.contains(f)) << f;
    EXPECT_EQ(h.measured_frames.at(f).size(), 122u) << f;
  }
  ASSERT_EQ(d.objects.size(), 1u);
  EXPECT_EQ(d.objects[0].name, "mustard_bottle");
  EXPECT_EQ(d.objects[0].object_id, "006_mustard_bottle");
  EXPECT_EQ(d.objects[0].X_WO.size(), 122u);
  EXPECT_EQ(d.provenance.size(), 244u);  // 122 hand files + the 122 object files used
  for (const SourceFile& f : d.provenance) {
    EXPECT_EQ(f.sha256.size(), 64u) << f.path;
    EXPECT_GT(f.bytes, 0u) << f.path;
  }
  EXPECT_NO_THROW(validate(d, "dexmv_relocate_mustard"));
  EXPECT_EQ(d.import_report["dexmv"]["object_files_unused"], 1);
  // The source's chain order is thumb, index, middle, ring, little.
  EXPECT_EQ(d.import_report["dexmv"]["finger_chains_thumb_to_little"], "0,1,2,3,4");
}

TEST_F(DexmvRecording, FingerGeometryIsPlausibleAndStable) {
  const auto frames = raw_keypoints();
  // Phalanx lengths (three per chain) 1.5-6 cm and stable to 1.5 mm over the recording (the
  // keypoints come from a fitted hand model of fixed shape).
  for (int c = 0; c < 5; ++c) {
    for (int j = 1; j < 4; ++j) {
      double lo = 1.0, hi = 0.0;
      for (const auto& k : frames) {
        const double l = (k[1 + 4 * c + j] - k[4 * c + j]).norm();
        lo = std::min(lo, l);
        hi = std::max(hi, l);
      }
      EXPECT_GT(lo, 0.015) << "chain " << c << " bone " << j;
      EXPECT_LT(hi, 0.06) << "chain " << c << " bone " << j;
      EXPECT_LT(hi - lo, 0.0015) << "chain " << c << " bone " << j;
    }
  }
  // Imported frames keep the keypoint distances (W is a rigid change of frame) and the finger
  // names follow the chains: thumb = keypoint 4, ..., little = keypoint 20.
  const HandTrack& h = demo().hands[0];
  const char* tips[] = {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"};
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Eigen::Vector3d p_wrist = h.X_WWrist[k].translation();
    for (int f = 0; f < 5; ++f) {
      const double expected =
          (frames[k][static_cast<std::size_t>(4 + 4 * f)] - frames[k][0]).norm();
      EXPECT_NEAR((h.measured_frames.at(tips[f])[k].translation() - p_wrist).norm(), expected,
                  1e-6);
    }
  }
  // The thumb base (keypoint 1) is the one far from the four MCPs, and the little finger is
  // the shortest chain.
  double little = 0.0, others = 1.0;
  for (int c = 1; c < 5; ++c) {
    double length = 0.0;
    for (int j = 1; j < 4; ++j) length += (frames[0][1 + 4 * c + j] - frames[0][4 * c + j]).norm();
    if (c == 4)
      little = length;
    else
      others = std::min(others, length);
  }
  EXPECT_LT(little, others);
}

// A copy of the recording whose keypoint files are rewritten (float64) by `edit`.
fs::path edited_recording(const std::string& name,
                          const std::function<void(std::vector<Eigen::Vector3d>&)>& edit) {
  const fs::path dir = temp_dir(name);
  fs::copy(kRecording, dir, fs::copy_options::recursive);
  for (int n = 1; n <= 122; ++n) {
    const fs::path p = dir / "hand_pose" / ("joints_" + std::to_string(n) + ".npy");
    const NpyArray a = read_npy(p);
    std::vector<Eigen::Vector3d> k(21);
    for (std::size_t i = 0; i < 21; ++i) k[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2)};
    edit(k);
    std::vector<double> values;
    for (const auto& v : k) values.insert(values.end(), {v.x(), v.y(), v.z()});
    write(p, npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (21, 3), }",
                       raw<double>(values)));
  }
  return dir;
}

TEST_F(DexmvRecording, FingerOrderAndSideComeFromTheGeometry) {
  // Chains stored in another order (little, ring, thumb, index, middle) are found again.
  const fs::path shuffled = edited_recording("shuffled", [](std::vector<Eigen::Vector3d>& k) {
    const std::vector<Eigen::Vector3d> original = k;
    const int source[5] = {4, 3, 0, 1, 2};  // stored chain c holds original chain source[c]
    for (int c = 0; c < 5; ++c) {
      for (int j = 0; j < 4; ++j) k[1 + 4 * c + j] = original[1 + 4 * source[c] + j];
    }
  });
  const Demonstration s = import_dexmv(shuffled, options());
  EXPECT_EQ(s.import_report["dexmv"]["finger_chains_thumb_to_little"], "2,3,4,1,0");
  EXPECT_EQ(s.hands[0].name, "right");
  EXPECT_EQ(s.contacts.size(), demo().contacts.size());
  for (std::size_t k = 0; k < s.num_samples(); k += 7) {
    EXPECT_LT((s.hands[0].measured_frames.at("thumb_tip")[k].matrix() -
               demo().hands[0].measured_frames.at("thumb_tip")[k].matrix())
                  .norm(),
              1e-6);
  }
  // The mirror image of the hand is a left hand.
  const fs::path mirrored = edited_recording("mirrored", [](std::vector<Eigen::Vector3d>& k) {
    for (auto& v : k) v.x() = -v.x();
  });
  const Demonstration m = import_dexmv(mirrored, options());
  EXPECT_EQ(m.hands[0].name, "left");
  EXPECT_EQ(m.hands[0].hand.side, core::HandSide::kLeft);
  EXPECT_EQ(m.import_report["dexmv"]["finger_chains_thumb_to_little"], "0,1,2,3,4");
  for (const ContactSample& c : m.contacts) EXPECT_EQ(c.a.rfind("left.", 0), 0u) << c.a;
  fs::remove_all(shuffled);
  fs::remove_all(mirrored);
  // Both sides follow "x distal, z dorsal": the flexed fingertips are at -z of the wrist.
  for (std::size_t k = 0; k < m.num_samples(); ++k) {
    const Eigen::Vector3d p = m.hands[0].X_WWrist[k].inverse() *
                              m.hands[0].measured_frames.at("middle_tip")[k].translation();
    EXPECT_LT(p.z(), 0.0);
  }
}

TEST_F(DexmvRecording, FramesAreProperRotations) {
  const Demonstration& d = demo();
  const auto check = [](const Eigen::Isometry3d& X) {
    EXPECT_LT((X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(X.linear().determinant(), 1.0, 1e-9);
  };
  for (const auto& X : d.objects[0].X_WO) check(X);
  for (const auto& [name, frames] : d.hands[0].measured_frames) {
    for (const auto& X : frames) check(X);
  }
  // Angles between frame axes are frame-invariant: the fingertip x (along the last phalanx)
  // against the wrist x (towards the middle MCP) matches the raw keypoints.
  const auto frames = raw_keypoints();
  for (std::size_t k = 0; k < d.num_samples(); ++k) {
    const auto& kp = frames[k];
    const double expected = (kp[4] - kp[3]).normalized().dot((kp[9] - kp[0]).normalized());
    const double actual = d.hands[0].measured_frames.at("thumb_tip")[k].linear().col(0).dot(
        d.hands[0].X_WWrist[k].linear().col(0));
    EXPECT_NEAR(actual, expected, 1e-6);
  }
  // Wrist x points towards the fingers, z out of the back of the hand: fingertips lie at
  // positive x and (flexed) at negative z of the wrist frame.
  for (std::size_t k = 0; k < d.num_samples(); ++k) {
    const Eigen::Vector3d p = d.hands[0].X_WWrist[k].inverse() *
                              d.hands[0].measured_frames.at("middle_tip")[k].translation();
    EXPECT_GT(p.x(), 0.05);
    EXPECT_LT(p.z(), 0.0);
  }
}

TEST_F(DexmvRecording, TableFrameFromTheBottleAtRest) {
  const Demonstration& d = demo();
  ASSERT_TRUE(d.table.has_value());
  const auto& X_WO = d.objects[0].X_WO;
  // The bottle stands on the table at the start: its bottom on z = 0, its axis vertical.
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(X_WO[static_cast<std::size_t>(k)].translation().z(), 0.0, 0.03) << k;
    EXPECT_GT(X_WO[static_cast<std::size_t>(k)].linear()(2, 2), 0.97) << k;
  }
  // Same relative hand-object poses with the hand camera as world.
  DexmvImportOptions o = options();
  o.world = DexmvWorldFrame::kHandCamera;
  const Demonstration c = import_dexmv(kRecording, o);
  EXPECT_FALSE(c.table.has_value());
  for (std::size_t k = 0; k < d.num_samples(); k += 10) {
    const Eigen::Isometry3d a = X_WO[k].inverse() * d.hands[0].X_WWrist[k];
    const Eigen::Isometry3d b = c.objects[0].X_WO[k].inverse() * c.hands[0].X_WWrist[k];
    EXPECT_LT((a.matrix() - b.matrix()).norm(), 1e-9);
  }
  EXPECT_EQ(c.contacts.size(), d.contacts.size());
}

TEST_F(DexmvRecording, BadInput) {
  DexmvImportOptions o = options();
  expect_input_error([&] { import_dexmv(kRecording / "absent", o); }, "absent");

  const fs::path dir = temp_dir("recording");
  fs::copy(kRecording, dir, fs::copy_options::recursive);
  fs::remove(dir / "object_pose" / "50.npy");
  expect_input_error([&] { import_dexmv(dir, o); }, "50.npy");
  fs::copy_file(kRecording / "object_pose" / "50.npy", dir / "object_pose" / "50.npy");

  write(dir / "hand_pose" / "joints_7.npy", "\x93NUMPY\x01");
  expect_input_error([&] { import_dexmv(dir, o); }, "joints_7.npy");
  fs::copy_file(kRecording / "hand_pose" / "joints_7.npy", dir / "hand_pose" / "joints_7.npy",
                fs::copy_options::overwrite_existing);

  write(dir / "object_pose" / "9.npy",
        npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }",
                  raw<double>({2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0})));
  expect_input_error([&] { import_dexmv(dir, o); }, "proper rotation");
  fs::copy_file(kRecording / "object_pose" / "9.npy", dir / "object_pose" / "9.npy",
                fs::copy_options::overwrite_existing);

  write(dir / "hand_pose" / "joints_8.npy",
        npy_bytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (21, 3), }",
                  raw<float>(std::vector<float>(63, 0.5f))));
  expect_input_error([&] { import_dexmv(dir, o); }, "degenerate hand");
  fs::copy_file(kRecording / "hand_pose" / "joints_8.npy", dir / "hand_pose" / "joints_8.npy",
                fs::copy_options::overwrite_existing);

  write(dir / "hand_pose" / "joints_8.npy",
        npy_bytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (20, 3), }",
                  raw<float>(std::vector<float>(60, 0.5f))));
  expect_input_error([&] { import_dexmv(dir, o); }, "(21, 3)");
  fs::copy_file(kRecording / "hand_pose" / "joints_8.npy", dir / "hand_pose" / "joints_8.npy",
                fs::copy_options::overwrite_existing);

  fs::remove(dir / "hand_pose" / "joints_60.npy");
  expect_input_error([&] { import_dexmv(dir, o); }, "joints_60.npy");
  fs::copy_file(kRecording / "hand_pose" / "joints_60.npy", dir / "hand_pose" / "joints_60.npy");

  EXPECT_EQ(import_dexmv(dir, o).num_samples(), 122u);  // repaired copy imports again
  o.rate_hz = 0.0;
  expect_input_error([&] { import_dexmv(dir, o); }, "rate_hz");
  fs::remove_all(dir);
}

TEST_F(DexmvRecording, ContactsWhereTheHandHoldsTheBottle) {
  const Demonstration& d = demo();
  for (const ContactSample& c : d.contacts) {
    EXPECT_EQ(c.b, "mustard_bottle");
    EXPECT_EQ(c.a.rfind("right.", 0), 0u) << c.a;
    EXPECT_LT(c.distance, 0.005);
    EXPECT_NEAR(c.nhat_BA_W.norm(), 1.0, 1e-9);
    // Witness points and normal agree with the signed distance (separated or penetrating).
    EXPECT_NEAR(c.nhat_BA_W.dot(c.p_WA - c.p_WB), c.distance, 1e-6) << c.a << " " << c.sample;
    EXPECT_NEAR((c.p_WA - c.p_WB).norm(), std::abs(c.distance), 1e-6) << c.a << " " << c.sample;
  }
  // A larger threshold finds every contact again, and more.
  DexmvImportOptions wide = options();
  wide.contact_threshold = 0.01;
  const Demonstration w = import_dexmv(kRecording, wide);
  std::set<std::pair<int, std::string>> wide_pairs;
  for (const ContactSample& c : w.contacts) wide_pairs.insert({c.sample, c.a});
  for (const ContactSample& c : d.contacts) EXPECT_TRUE(wide_pairs.contains({c.sample, c.a}));
  EXPECT_GT(w.contacts.size(), d.contacts.size());
  EXPECT_TRUE(std::is_sorted(d.contacts.begin(), d.contacts.end(),
                             [](const auto& a, const auto& b) { return a.sample < b.sample; }));
  // The bottle is carried while it is more than 3 cm above its resting height (at rest the
  // estimate jitters by about 1 cm, with one 2.4 cm outlier at sample 5).
  std::vector<int> lifted;
  for (std::size_t k = 0; k < d.num_samples(); ++k) {
    if (d.objects[0].X_WO[k].translation().z() > 0.03) lifted.push_back(static_cast<int>(k));
  }
  ASSERT_GT(lifted.size(), 20u);
  const std::set<int> any = contact_samples();
  ASSERT_FALSE(any.empty());
  // Reach: no contact during the first 50 samples (1.7 s), the first one before the lift.
  EXPECT_GE(*any.begin(), 50);
  EXPECT_LT(*any.begin(), lifted.front());
  // Carry: every lifted sample has contacts of at least three fingers, and the thumb opposes
  // them in most of those samples.
  int thumb = 0;
  const std::set<int> thumb_samples = contact_samples("right.thumb_distal");
  for (const int k : lifted) {
    std::set<std::string> fingers;
    for (const ContactSample& c : d.contacts) {
      if (c.sample == k) fingers.insert(c.a.substr(6, c.a.find('_') - 6));
    }
    EXPECT_GE(fingers.size(), 3u) << "sample " << k;
    thumb += thumb_samples.contains(k) ? 1 : 0;
  }
  EXPECT_GT(thumb, static_cast<int>(lifted.size() * 3 / 4));
}

}  // namespace
}  // namespace dexpbd::capture
