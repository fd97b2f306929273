// Tests of the scripted teacher's task scripts (capture/src/synth_tasks.cpp, synth_task_*.cpp):
// determinism, variation, smoothness, rest at segment boundaries, and that the contacts the
// scripts claim really hold in the geometry (measured here independently with core collision
// queries on the human hand model's capsules and the objects' full meshes).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/capture/devices.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/mesh.hpp"
#include "dexpbd/core/object.hpp"

namespace dexpbd::capture::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

const std::filesystem::path& objects_root() {
  static const std::filesystem::path root = std::filesystem::path(DEXPBD_DATASETS_DIR) / "objects";
  return root;
}

std::unique_ptr<TaskScript> make(const std::string& task, int index, std::uint64_t seed = 7) {
  static core::ObjectLibrary library(objects_root());
  std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(index));
  return make_task_script(task, index, rng, library);
}

// Geometry of a script's world, built from core only (independent of the scripts' own queries).
class World {
 public:
  explicit World(const TaskScript& script) : script_(script) {
    for (const auto& info : script.hands()) {
      core::HumanHandParameters p = info.hand;
      hands_.push_back(std::make_shared<const core::KinematicModel>(core::build_human_hand(p)));
      sides_.push_back(core::to_string(p.side));
    }
    core::ObjectLibrary library(objects_root());
    for (const auto& o : script.objects()) {
      const auto model = library.get(o.object_id);
      models_.push_back(model);
      const core::WorldBody body =
          core::make_object_body(o.name, *model, Eigen::Isometry3d::Identity());
      bodies_[o.name] = body.distance.empty() ? body.collision : body.distance;
    }
    core::SceneTable table = script.table();
    table_X_ = table.X_WT;
    table.X_WT = Eigen::Isometry3d::Identity();
    bodies_["table"] = core::make_table_body(table).collision;
    for (const auto& ob : script.obstacles()) {
      EXPECT_EQ(ob.kind, core::SceneObstacle::Kind::kBox);
      bodies_[ob.name] =
          core::make_box_body(ob.name, ob.size, Eigen::Isometry3d::Identity()).collision;
      obstacle_X_[ob.name] = ob.X_WO;
    }
  }

  int num_hands() const { return static_cast<int>(hands_.size()); }
  const std::string& side(int h) const { return sides_[h]; }
  const core::KinematicModel& hand(int h) const { return *hands_[h]; }
  const core::ObjectModel& object(int i) const { return *models_[i]; }
  bool is_body(const std::string& name) const { return bodies_.count(name) > 0; }

  Eigen::Isometry3d body_pose(const TrueState& st, const std::string& name) const {
    if (name == "table") return table_X_;
    for (std::size_t i = 0; i < script_.objects().size(); ++i) {
      if (script_.objects()[i].name == name) return st.X_WO[i];
    }
    return obstacle_X_.at(name);
  }

  std::vector<Eigen::Isometry3d> links(const TrueState& st, int h) const {
    core::KinematicData data(*hands_[h]);
    data.X_WRoot = st.X_WWrist[h];
    core::forward_kinematics(*hands_[h], data, st.q[h]);
    return data.X_WL;
  }

  Eigen::Isometry3d frame(const TrueState& st, int h, const std::string& frame) const {
    core::KinematicData data(*hands_[h]);
    data.X_WRoot = st.X_WWrist[h];
    core::forward_kinematics(*hands_[h], data, st.q[h]);
    return core::frame_pose(*hands_[h], data, hands_[h]->frame_index(frame));
  }

  double shapes_distance(const std::vector<core::CollisionShape>& a, const Eigen::Isometry3d& X_WA,
                         const std::string& body, const Eigen::Isometry3d& X_WB) const {
    double best = 1e9;
    const Eigen::Isometry3d X_BA = X_WB.inverse() * X_WA;
    for (const auto& sa : a) {
      for (const auto& sb : bodies_.at(body)) {
        best = std::min(best,
                        core::shape_distance(sa, X_BA, sb, Eigen::Isometry3d::Identity()).distance);
      }
    }
    return best;
  }

  // Signed distance between hand h's link and a body.
  double link_distance(const TrueState& st, int h, const std::string& link,
                       const std::string& body) const {
    const auto X_WL = links(st, h);
    return link_distance(X_WL, h, hands_[h]->link_index(link), body, body_pose(st, body));
  }
  double link_distance(const std::vector<Eigen::Isometry3d>& X_WL, int h, int link,
                       const std::string& body, const Eigen::Isometry3d& X_WB) const {
    std::vector<core::CollisionShape> shapes;
    for (const auto& placed : hands_[h]->links()[link].collision) {
      shapes.push_back(shape_cache(h, link, placed));
    }
    if (shapes.empty()) return 1e9;
    return shapes_distance(shapes, X_WL[link], body, X_WB);
  }

  double body_distance(const TrueState& st, const std::string& a, const std::string& b) const {
    return shapes_distance(bodies_.at(a), body_pose(st, a), b, body_pose(st, b));
  }

  // Distance between two named models ("right.index_distal", "spoon", "table", obstacles).
  double distance(const TrueState& st, const std::string& a, const std::string& b) const {
    const auto dot = a.find('.');
    if (dot != std::string::npos) {
      const std::string side = a.substr(0, dot);
      for (int h = 0; h < num_hands(); ++h) {
        if (sides_[h] == side) return link_distance(st, h, a.substr(dot + 1), b);
      }
      ADD_FAILURE() << "no hand for " << a;
      return 1e9;
    }
    return body_distance(st, a, b);
  }

 private:
  const core::CollisionShape& shape_cache(int h, int link, const core::PlacedShape& placed) const {
    const std::string key = std::to_string(h) + ":" + std::to_string(link) + ":" + placed.name;
    auto it = cache_.find(key);
    if (it == cache_.end()) it = cache_.emplace(key, core::make_collision_shape(placed)).first;
    return it->second;
  }

  const TaskScript& script_;
  std::vector<std::shared_ptr<const core::KinematicModel>> hands_;
  std::vector<std::string> sides_;
  std::vector<std::shared_ptr<const core::ObjectModel>> models_;
  std::map<std::string, std::vector<core::CollisionShape>> bodies_;
  Eigen::Isometry3d table_X_ = Eigen::Isometry3d::Identity();
  std::map<std::string, Eigen::Isometry3d> obstacle_X_;
  mutable std::map<std::string, core::CollisionShape> cache_;
};

double rotation_angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// Max absolute difference between two states (joint angles, poses, forces).
double state_difference(const TrueState& a, const TrueState& b) {
  double d = 0.0;
  for (std::size_t h = 0; h < a.q.size(); ++h) {
    d = std::max(d, (a.q[h] - b.q[h]).cwiseAbs().maxCoeff());
    d = std::max(d, (a.X_WWrist[h].matrix() - b.X_WWrist[h].matrix()).cwiseAbs().maxCoeff());
    d = std::max(d, (a.forces[h] - b.forces[h]).cwiseAbs().maxCoeff());
  }
  for (std::size_t i = 0; i < a.X_WO.size(); ++i) {
    d = std::max(d, (a.X_WO[i].matrix() - b.X_WO[i].matrix()).cwiseAbs().maxCoeff());
  }
  return d;
}

// Rates of a state by central differences: [joint rad/s, wrist m/s, wrist rad/s, force N/s,
// object m/s, object rad/s] maxima over hands/objects.
std::array<double, 6> rates(const TaskScript& script, double t, double h) {
  const TrueState a = script.state(t - h), b = script.state(t + h);
  std::array<double, 6> r{};
  for (std::size_t k = 0; k < a.q.size(); ++k) {
    r[0] = std::max(r[0], (b.q[k] - a.q[k]).cwiseAbs().maxCoeff() / (2 * h));
    r[1] = std::max(r[1],
                    (b.X_WWrist[k].translation() - a.X_WWrist[k].translation()).norm() / (2 * h));
    r[2] =
        std::max(r[2], rotation_angle(a.X_WWrist[k].linear().transpose() * b.X_WWrist[k].linear()) /
                           (2 * h));
    r[3] = std::max(r[3], (b.forces[k] - a.forces[k]).cwiseAbs().maxCoeff() / (2 * h));
  }
  for (std::size_t i = 0; i < a.X_WO.size(); ++i) {
    r[4] = std::max(r[4], (b.X_WO[i].translation() - a.X_WO[i].translation()).norm() / (2 * h));
    r[5] = std::max(r[5],
                    rotation_angle(a.X_WO[i].linear().transpose() * b.X_WO[i].linear()) / (2 * h));
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// The bottle cap object (datasets/objects/cap_30mm): a closed cylinder generated here. Set
// DEXPBD_REGENERATE=1 to (re)write its mesh, convex piece and metadata.

constexpr double kCapRadius = 0.015, kCapHeight = 0.018;
constexpr int kCapSides = 48;

core::TriangleMesh cap_mesh() {
  core::TriangleMesh mesh;
  mesh.vertices.push_back(Eigen::Vector3d(0, 0, 0));           // bottom centre
  mesh.vertices.push_back(Eigen::Vector3d(0, 0, kCapHeight));  // top centre
  for (int i = 0; i < kCapSides; ++i) {
    const double a = 2.0 * kPi * i / kCapSides;
    const Eigen::Vector3d r(kCapRadius * std::cos(a), kCapRadius * std::sin(a), 0.0);
    mesh.vertices.push_back(r);
    mesh.vertices.push_back(r + Eigen::Vector3d(0, 0, kCapHeight));
  }
  for (int i = 0; i < kCapSides; ++i) {
    const int b0 = 2 + 2 * i, t0 = b0 + 1;
    const int b1 = 2 + 2 * ((i + 1) % kCapSides), t1 = b1 + 1;
    mesh.faces.push_back(Eigen::Vector3i(0, b1, b0));  // bottom, facing -z
    mesh.faces.push_back(Eigen::Vector3i(1, t0, t1));  // top, facing +z
    mesh.faces.push_back(Eigen::Vector3i(b0, b1, t1));
    mesh.faces.push_back(Eigen::Vector3i(b0, t1, t0));
  }
  return mesh;
}

TEST(CapObject, CommittedCapIsTheGeneratedCylinder) {
  const std::filesystem::path dir = objects_root() / "cap_30mm";
  const char* regenerate = std::getenv("DEXPBD_REGENERATE");
  const core::TriangleMesh mesh = cap_mesh();
  if (regenerate != nullptr && std::string(regenerate) == "1") {
    std::filesystem::create_directories(dir);
    core::save_mesh_ply(mesh, dir / "mesh.ply");
    {
      std::ofstream obj(dir / "collision_convex.obj");
      obj << "o convex_0\n";
      obj.precision(9);
      for (const auto& v : mesh.vertices)
        obj << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
      for (const auto& f : mesh.faces)
        obj << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
    }
    const core::Json meta = {
        {"schema_version", 1},
        {"id", "cap_30mm"},
        {"name", "bottle cap"},
        {"shape_class", "upright"},
        {"mesh", "mesh.ply"},
        {"convex", "collision_convex.obj"},
        {"mass", 0.004},
        {"com", {0, 0, 0}},
        {"inertia", {{1e-7, 0, 0}, {0, 1e-7, 0}, {0, 0, 1e-7}}},
        {"friction", 0.4},
        {"frames", core::Json::array()},
        {"license",
         "generated by dexpbd (tests/capture/synth_tasks_test.cpp), same license as dexpbd. See "
         "datasets/objects/LICENSE.md."}};
    core::write_json_file_atomic(meta, dir / "object.json");
    core::regenerate_object_metadata(dir);
  }
  const auto cap = core::load_object(dir);
  ASSERT_EQ(cap->mesh->num_vertices(), mesh.num_vertices());
  ASSERT_EQ(cap->mesh->num_faces(), mesh.num_faces());
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    EXPECT_LT((cap->mesh->vertices[i] - mesh.vertices[i]).norm(), 1e-6) << "vertex " << i;
  }
  EXPECT_NEAR(cap->mesh->volume(), kPi * kCapRadius * kCapRadius * kCapHeight * 0.997, 2e-7);
  EXPECT_NEAR(cap->frame("bottom").X_OF.translation().z(), 0.0, 1e-9);
  EXPECT_NEAR(cap->frame("top").X_OF.translation().z(), kCapHeight, 1e-9);
  EXPECT_NEAR(cap->p_OCom.z(), 0.5 * kCapHeight, 1e-6);
  EXPECT_EQ(cap->convex_pieces.size(), 1u);
}

class TaskScripts : public ::testing::TestWithParam<std::string> {};

TEST(TaskScriptRegistry, ListsTheThreeTasksAndRejectsUnknownOnes) {
  EXPECT_EQ(task_names(), (std::vector<std::string>{"spoon-lift", "bottle-open", "bottle-fridge"}));
  core::ObjectLibrary library(objects_root());
  std::mt19937_64 rng(1);
  try {
    (void)make_task_script("juggle", 0, rng, library);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("juggle"), std::string::npos) << what;
    for (const auto& name : task_names()) EXPECT_NE(what.find(name), std::string::npos) << what;
  }
  EXPECT_THROW((void)make_task_script("spoon-lift", -1, rng, library), InputError);
  EXPECT_THROW((void)make_task_script("bottle-fridge", -1, rng, library), InputError);
}

TEST_P(TaskScripts, SameSeedGivesIdenticalStatesAndDifferentIndexDifferentParameters) {
  const auto a = make(GetParam(), 0), b = make(GetParam(), 0), c = make(GetParam(), 1);
  EXPECT_EQ(a->task(), GetParam());
  EXPECT_EQ(a->parameters(), b->parameters());
  EXPECT_NE(a->parameters(), c->parameters());
  ASSERT_DOUBLE_EQ(a->duration(), b->duration());
  for (double t = 0.0; t <= a->duration(); t += 0.37) {
    EXPECT_EQ(state_difference(a->state(t), b->state(t)), 0.0) << "t = " << t;
  }
  // state(t) is pure: asking again (in another order) gives the same answer.
  const TrueState s1 = a->state(3.3);
  (void)a->state(1.0);
  EXPECT_EQ(state_difference(s1, a->state(3.3)), 0.0);
  EXPECT_GT(state_difference(a->state(0.5 * a->duration()), c->state(0.5 * a->duration())), 1e-4);
}

TEST_P(TaskScripts, SegmentsAreOrderedAndHaveTheSameNamesInEveryDemonstration) {
  std::vector<std::string> names0;
  for (int i = 0; i < 5; ++i) {
    const auto s = make(GetParam(), i);
    EXPECT_GE(s->duration(), 8.0);
    EXPECT_LE(s->duration(), 22.0);
    const auto& segs = s->segments();
    ASSERT_GE(segs.size(), 3u);
    EXPECT_DOUBLE_EQ(segs.front().begin_s, 0.0);
    EXPECT_DOUBLE_EQ(segs.back().end_s, s->duration());
    std::vector<std::string> names;
    for (std::size_t k = 0; k < segs.size(); ++k) {
      EXPECT_GT(segs[k].end_s - segs[k].begin_s, 0.5) << segs[k].name;
      if (k > 0) {
        EXPECT_DOUBLE_EQ(segs[k].begin_s, segs[k - 1].end_s);
      }
      names.push_back(segs[k].name);
    }
    if (i == 0) names0 = names;
    EXPECT_EQ(names, names0);
    ASSERT_EQ(s->hands().size(), s->state(0.0).q.size());
    for (const auto& info : s->hands()) {
      EXPECT_EQ(info.force_channels.size(), static_cast<std::size_t>(kTactileChannels));
    }
  }
}

TEST_P(TaskScripts, MotionIsSmoothAndRestsAtSegmentBoundaries) {
  for (int i = 0; i < 2; ++i) {
    const auto s = make(GetParam(), i);
    const double h = 1e-3;
    std::array<double, 6> previous = rates(*s, h, h);
    for (double t = h; t < s->duration() - h; t += 0.004) {
      const auto r = rates(*s, t, h);
      EXPECT_LT(r[0], 6.0) << "joint rate at t = " << t;
      EXPECT_LT(r[1], 1.5) << "wrist speed at t = " << t;
      EXPECT_LT(r[2], 6.0) << "wrist angular rate at t = " << t;
      EXPECT_LT(r[3], 80.0) << "force rate at t = " << t;
      EXPECT_LT(r[4], 1.5) << "object speed at t = " << t;
      // Continuous velocity: no jumps between neighbouring samples (4 ms apart).
      EXPECT_LT(std::abs(r[1] - previous[1]), 0.1) << "wrist speed jump at t = " << t;
      EXPECT_LT(std::abs(r[0] - previous[0]), 0.5) << "joint rate jump at t = " << t;
      previous = r;
      const auto st = s->state(t);
      for (const auto& f : st.forces) {
        EXPECT_GE(f.minCoeff(), 0.0);
        EXPECT_LE(f.maxCoeff(), 12.0);
      }
    }
    for (std::size_t k = 1; k < s->segments().size(); ++k) {
      const double tb = s->segments()[k].begin_s;
      for (double dt : {-0.08, 0.0, 0.08}) {
        const auto r = rates(*s, tb + dt, h);
        for (double v : r) EXPECT_LT(v, 1e-9) << "not at rest near boundary " << tb;
      }
    }
  }
}

// Per hand, the speeds a segmenter sees, by central differences of the noise-free state: [norm of
// the 20 joint velocities rad/s, wrist m/s, wrist rad/s, norm of the force rates N/s].
std::vector<std::array<double, 4>> hand_speeds(const TaskScript& script, double t, double h) {
  const TrueState a = script.state(t - h), b = script.state(t + h);
  std::vector<std::array<double, 4>> v(a.q.size());
  for (std::size_t k = 0; k < a.q.size(); ++k) {
    v[k][0] = (b.q[k] - a.q[k]).norm() / (2 * h);
    v[k][1] = (b.X_WWrist[k].translation() - a.X_WWrist[k].translation()).norm() / (2 * h);
    v[k][2] = rotation_angle(a.X_WWrist[k].linear().transpose() * b.X_WWrist[k].linear()) / (2 * h);
    v[k][3] = (b.forces[k] - a.forces[k]).norm() / (2 * h);
  }
  return v;
}

// Typical sensor-noise levels of those speeds (a motion slower than this is invisible).
constexpr std::array<double, 4> kNoiseLevel{0.35, 0.015, 0.06, 1.0};

bool imperceptible(const TaskScript& script, double t) {
  for (const auto& v : hand_speeds(script, t, 1e-3)) {
    for (int m = 0; m < 4; ++m) {
      if (v[m] > kNoiseLevel[m]) return false;
    }
  }
  return true;
}

// The ground-truth boundaries are recoverable from noisy data: around every boundary the span
// where all true hand speeds are below the sensors' noise levels (the rest a segmenter can see)
// is centred on the boundary within one sample at 25 Hz, and extends at most ~0.2 s beyond the
// scripted dwell on either side (the motions next to a dwell are perceptible right away).
TEST_P(TaskScripts, PerceptibleRestsAreCentredOnTheBoundaries) {
  const double step = 0.002;
  for (int i = 0; i < 6; ++i) {
    const auto s = make(GetParam(), i);
    const auto dwell = s->parameters().at("dwell_s").get<std::vector<double>>();
    for (std::size_t k = 1; k < s->segments().size(); ++k) {
      const double tb = s->segments()[k].begin_s;
      ASSERT_TRUE(imperceptible(*s, tb));
      double lo = tb, hi = tb;
      while (lo > 0.0 && imperceptible(*s, lo - step)) lo -= step;
      while (hi < s->duration() && imperceptible(*s, hi + step)) hi += step;
      const double centre = 0.5 * (lo + hi);
      const double half_dwell = 0.5 * dwell[k];
      std::printf(
          "%s demo %d boundary %zu: rest [%+.3f, %+.3f] s around it, dwell +-%.3f, "
          "centre %+.3f s\n",
          GetParam().c_str(), i, k, lo - tb, hi - tb, half_dwell, centre - tb);
      // Within 1.5 samples at 25 Hz (the segmentation score allows 2): measured up to 0.051 s
      // (bottle-fridge, grasp boundary: the squeeze starts while the fingertips close).
      EXPECT_LE(std::abs(centre - tb), 0.06)
          << "demo " << i << " boundary " << k << " (" << s->segments()[k].name << ")";
      EXPECT_LE(tb - lo - half_dwell, 0.2) << "demo " << i << " boundary " << k;
      EXPECT_LE(hi - tb - half_dwell, 0.2) << "demo " << i << " boundary " << k;
    }
  }
}

// Every intended contact holds (distance < 5 mm) for most of its segment, no hand link
// penetrates an object or the table by more than 3 mm, and a tactile channel reports force only
// when its link touches something.
TEST_P(TaskScripts, IntendedContactsHoldAndHandsDoNotPenetrate) {
  for (int i = 0; i < 2; ++i) {
    const auto s = make(GetParam(), i);
    const World world(*s);
    for (const auto& seg : s->segments()) {
      ASSERT_FALSE(seg.intended_contacts.empty()) << seg.name;
      for (const auto& [a, b] : seg.intended_contacts) {
        int samples = 0, touching = 0;
        double worst = -1e9;
        for (double t = seg.begin_s; t < seg.end_s; t += 0.1) {
          const double d = world.distance(s->state(t), a, b);
          ++samples;
          if (d < 0.005) ++touching;
          if (a.find('.') != std::string::npos) worst = std::max(worst, -d);
        }
        EXPECT_GE(touching, 0.8 * samples)
            << "demo " << i << " segment " << seg.name << ": " << a << " - " << b << " touches in "
            << touching << " of " << samples << " samples";
        EXPECT_LT(worst, 0.002) << seg.name << ": " << a << " - " << b << " penetrates";
      }
    }
    std::vector<std::string> bodies;
    for (const auto& o : s->objects()) bodies.push_back(o.name);
    bodies.push_back("table");
    for (const auto& ob : s->obstacles()) bodies.push_back(ob.name);
    for (double t = 0.0; t <= s->duration(); t += 0.1) {
      const TrueState st = s->state(t);
      for (int h = 0; h < world.num_hands(); ++h) {
        const auto X_WL = world.links(st, h);
        const auto& model = world.hand(h);
        std::map<std::string, double> nearest;
        for (int l = 0; l < model.num_links(); ++l) {
          if (model.links()[l].collision.empty()) continue;
          double near = 1e9;
          for (const auto& body : bodies) {
            const double d = world.link_distance(X_WL, h, l, body, world.body_pose(st, body));
            near = std::min(near, d);
            EXPECT_GT(d, -0.003) << "demo " << i << " t = " << t << ": " << world.side(h) << "."
                                 << model.links()[l].name << " penetrates " << body;
          }
          nearest[model.links()[l].name] = near;
        }
        const auto& channels = s->hands()[h].force_channels;
        for (std::size_t c = 0; c < channels.size(); ++c) {
          if (st.forces[h][c] > 0.2) {
            EXPECT_LT(nearest.at(channels[c]), 0.005)
                << "demo " << i << " t = " << t << ": force on " << world.side(h) << "."
                << channels[c] << " without contact";
          }
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllTasks, TaskScripts,
                         ::testing::Values("spoon-lift", "bottle-open", "bottle-fridge"),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

int segment_index(const TaskScript& s, const std::string& name) {
  for (std::size_t k = 0; k < s.segments().size(); ++k) {
    if (s.segments()[k].name == name) return static_cast<int>(k);
  }
  ADD_FAILURE() << "no segment " << name;
  return 0;
}

// The spoon lies upside down and rests on the back of its bowl and its handle, the centre of
// mass between them; the index presses the bowl beyond the bowl's support, so the spoon
// see-saws about that support (not about the curled-up tip, which stays clear of the table) and
// the handle rises.
TEST(SpoonLift, HandleTipsUpWhileTheBowlSideRestsOnTheTableThenTheSpoonIsLifted) {
  for (int i = 0; i < 3; ++i) {
    const auto s = make("spoon-lift", i);
    const World world(*s);
    const auto& spoon = world.object(0);
    const Eigen::Vector3d u_O = spoon.frame("com").X_OF.linear().col(0);  // towards the tip
    const auto& press = s->segments()[segment_index(*s, "press_bowl")];
    const auto& lift = s->segments()[segment_index(*s, "lift")];
    auto elevation = [&](const TrueState& st) {  // of the handle over the tip [rad]
      const Eigen::Vector3d u_W = st.X_WO[0].linear() * u_O;
      return std::asin(std::clamp(-u_W.z(), -1.0, 1.0));
    };
    auto along = [&](const Eigen::Vector3d& p_O) { return (p_O - spoon.p_OCom).dot(u_O); };
    double front = -1e9;  // the tip's end along u
    for (const auto& v : spoon.mesh->vertices) front = std::max(front, along(v));
    const double e0 = elevation(s->state(press.begin_s));
    const TrueState pressed = s->state(press.end_s);
    EXPECT_GE(elevation(pressed) - e0, 9.5 * kPi / 180.0) << "demo " << i;
    EXPECT_LE(elevation(pressed) - e0, 13.5 * kPi / 180.0) << "demo " << i;
    // Resting flat: the vertices within 0.5 mm of the table lie on both sides of the centre of
    // mass along the spoon (the bowl in front, the handle behind), concave side down.
    {
      const TrueState st = s->state(press.begin_s);
      double zmin = 1e9;
      for (const auto& v : spoon.mesh->vertices) zmin = std::min(zmin, (st.X_WO[0] * v).z());
      double behind = 1e9, ahead = -1e9;
      for (const auto& v : spoon.mesh->vertices) {
        if ((st.X_WO[0] * v).z() > zmin + 0.0005) continue;
        behind = std::min(behind, along(v));
        ahead = std::max(ahead, along(v));
      }
      EXPECT_LT(behind, -0.01) << "demo " << i;
      EXPECT_GT(ahead, 0.05) << "demo " << i;
      const Eigen::Vector3d concave_W =
          st.X_WO[0].linear() * spoon.frame("bowl").X_OF.linear().col(2);
      EXPECT_LT(concave_W.z(), -0.99) << "demo " << i;
    }
    // Throughout the press the spoon's lowest point is on the table; in the second half it is the
    // bowl's support: on the bowl side of the centre of mass, behind the pressing fingertip
    // (which is beyond it, towards the tip) and well behind the tip, which stays clear.
    for (double t = press.begin_s; t <= press.end_s; t += 0.1) {
      const TrueState st = s->state(t);
      EXPECT_LT(world.body_distance(st, "spoon", "table"), 0.003) << "t = " << t;
      EXPECT_GT(world.body_distance(st, "spoon", "table"), -0.002) << "t = " << t;
      double zmin = 1e9;
      Eigen::Vector3d lowest = Eigen::Vector3d::Zero();
      for (const auto& v : spoon.mesh->vertices) {
        const Eigen::Vector3d p = st.X_WO[0] * v;
        if (p.z() < zmin) {
          zmin = p.z();
          lowest = v;
        }
      }
      const Eigen::Vector3d p_tip_O =
          st.X_WO[0].inverse() * world.frame(st, 0, "index_tip").translation();
      if (t > press.begin_s + 0.5 * (press.end_s - press.begin_s)) {
        EXPECT_GT(along(lowest), 0.05) << "support not on the bowl side";
        EXPECT_LT(along(lowest), front - 0.02) << "pivoting about the tip";
        EXPECT_GT(along(p_tip_O) - along(lowest), 0.015) << "press not beyond the support";
        double tip_clearance = 1e9;
        for (const auto& v : spoon.mesh->vertices) {
          if (along(v) > front - 0.015)
            tip_clearance = std::min(tip_clearance, (st.X_WO[0] * v).z());
        }
        EXPECT_GT(tip_clearance - zmin, 0.001) << "t = " << t;
      }
      // The pressing fingertip is on the front half of the spoon (bowl side of the com).
      EXPECT_GT(along(p_tip_O), 0.05);
    }
    // At the end the spoon is held above the table by the left hand only.
    const TrueState end = s->state(s->duration());
    EXPECT_GT(world.body_distance(end, "spoon", "table"), 0.06);
    EXPECT_GT(world.distance(end, "right.index_distal", "spoon"), 0.02);
    EXPECT_LT(world.distance(end, "left.index_distal", "spoon"), 0.003);
    EXPECT_LT(world.distance(end, "left.thumb_distal", "spoon"), 0.003);
    // The spoon moves rigidly with the left wrist during the lift.
    const TrueState l0 = s->state(lift.begin_s + 0.3), l1 = s->state(lift.end_s);
    const Eigen::Isometry3d X_a = l0.X_WWrist[1].inverse() * l0.X_WO[0];
    const Eigen::Isometry3d X_b = l1.X_WWrist[1].inverse() * l1.X_WO[0];
    EXPECT_LT((X_a.matrix() - X_b.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// Pressed beside its centre line, the tipped spoon does not balance on the pivot: it rolls until
// a second vertex of its convex pieces (the collision geometry physics rests it on) comes down,
// and at the press's end rests on two points of the bowl's back, a few millimetres apart, with
// the fingertip on the side it rolled towards.
TEST(SpoonLift, PressedBesideTheCentreLineTheTippedSpoonRestsOnTwoPointsOfTheBowl) {
  for (int i = 0; i < 3; ++i) {
    const auto s = make("spoon-lift", i);
    const World world(*s);
    const auto& spoon = world.object(0);
    ASSERT_FALSE(spoon.convex_pieces.empty());
    const Eigen::Matrix3d R_OU = spoon.frame("com").X_OF.linear();
    const auto& press = s->segments()[segment_index(*s, "press_bowl")];
    const TrueState st = s->state(press.end_s);
    std::vector<Eigen::Vector3d> low;  // world points of the pieces within 0.2 mm of the lowest
    double zmin = 1e9;
    for (const auto& piece : spoon.convex_pieces)
      for (const auto& v : piece->vertices) zmin = std::min(zmin, (st.X_WO[0] * v).z());
    for (const auto& piece : spoon.convex_pieces)
      for (const auto& v : piece->vertices)
        if ((st.X_WO[0] * v).z() < zmin + 2e-4) low.push_back(st.X_WO[0] * v);
    double span = 0.0;
    for (const auto& a : low)
      for (const auto& b : low) span = std::max(span, (a - b).norm());
    EXPECT_GT(span, 0.002) << "demo " << i << ": balancing on one point";
    EXPECT_LT(span, 0.02) << "demo " << i;
    // The fingertip 2-8 mm beside the centre line (the line through the centre of mass along
    // the spoon), on the com frame's +y side.
    const Eigen::Vector3d p_tip_O =
        st.X_WO[0].inverse() * world.frame(st, 0, "index_tip").translation();
    const double beside = (p_tip_O - spoon.p_OCom).dot(R_OU.col(1));
    EXPECT_GT(beside, 0.002) << "demo " << i;
    EXPECT_LT(beside, 0.008) << "demo " << i;
  }
}

// The right thumb and index fingertips (distal links, near their tips) hold the cap while it
// turns about the bottle's axis; the bottle stays put and upright.
TEST(BottleOpen, CapTurnsAboutTheBottleAxisWhileTheBottleStaysPut) {
  for (int i = 0; i < 3; ++i) {
    const auto s = make("bottle-open", i);
    const World world(*s);
    const auto& twist = s->segments()[segment_index(*s, "twist_cap")];
    const TrueState a = s->state(twist.begin_s), b = s->state(twist.end_s);
    // Cap rotation relative to the bottle, about the bottle's vertical axis.
    const Eigen::Matrix3d R_rel = (a.X_WO[0].inverse() * a.X_WO[1]).linear().transpose() *
                                  (b.X_WO[0].inverse() * b.X_WO[1]).linear();
    const Eigen::AngleAxisd turn(R_rel);
    EXPECT_GE(turn.angle(), 30.0 * kPi / 180.0) << "demo " << i;
    EXPECT_GT(std::abs(turn.axis().dot(a.X_WO[0].linear().col(2))), 0.999);
    // The cap stays seated on the bottle and the bottle on the table, in place within 1 mm.
    for (double t = twist.begin_s; t <= twist.end_s; t += 0.1) {
      const TrueState st = s->state(t);
      EXPECT_LT((st.X_WO[0].translation() - a.X_WO[0].translation()).norm(), 1e-3);
      EXPECT_LT(rotation_angle(st.X_WO[0].linear().transpose() * a.X_WO[0].linear()), 1e-3);
      EXPECT_LT(world.body_distance(st, "bottle", "table"), 0.003);
      EXPECT_LT(world.body_distance(st, "cap", "bottle"), 0.005);
      EXPECT_LT(world.distance(st, "right.thumb_distal", "cap"), 0.002);
      EXPECT_LT(world.distance(st, "right.index_distal", "cap"), 0.002);
      // The fingertip itself (its pad, not a phalanx further up) is on the cap: the tip point
      // is within 13 mm of the cap's side surface, level with the cap.
      for (const char* tip : {"index_tip", "thumb_tip"}) {
        const Eigen::Vector3d p_C = st.X_WO[1].inverse() * world.frame(st, 0, tip).translation();
        EXPECT_LT(std::abs(p_C.head<2>().norm() - kCapRadius), 0.013) << tip << " t = " << t;
        EXPECT_GT(p_C.z(), -0.008) << tip << " t = " << t;
        EXPECT_LT(p_C.z(), kCapHeight + 0.005) << tip << " t = " << t;
      }
    }
    // Upright bottle (z of its frame along the world vertical) and released at the end.
    EXPECT_GT(a.X_WO[0].linear()(2, 2), std::cos(1.0 * kPi / 180.0));
    const TrueState end = s->state(s->duration());
    EXPECT_GT(world.distance(end, "right.index_distal", "cap"), 0.03);
    EXPECT_GT(world.distance(end, "left.palm", "bottle"), 0.03);
  }
}

// The door is reachable from the table and clear of it and of the teacher; the bottle is carried
// from the table onto the shelf floor without entering the door's boxes and ends upright on it.
TEST(BottleFridge, BottleGoesFromTheTableOntoTheDoorShelfAroundTheLip) {
  const std::vector<std::string> boxes = {"door_panel", "shelf_floor", "shelf_lip",
                                          "shelf_side_left", "shelf_side_right"};
  for (int i = 0; i < 3; ++i) {
    const auto s = make("bottle-fridge", i);
    const World world(*s);
    for (const auto& name : boxes) EXPECT_TRUE(world.is_body(name)) << name;
    const double angle = s->parameters().at("door_angle_deg").get<double>();
    EXPECT_GE(angle, 60.0);
    EXPECT_LE(angle, 110.0);
    // Clear of the table and of the teacher standing at its near right corner (a torso box);
    // the shelf within arm's reach of the teacher's right shoulder.
    const TrueState start = s->state(0.0), end = s->state(s->duration());
    const core::CollisionShape torso =
        core::make_box_body("torso", Eigen::Vector3d(0.25, 0.40, 0.80),
                            Eigen::Isometry3d::Identity())
            .collision.front();
    Eigen::Isometry3d X_WTorso = Eigen::Isometry3d::Identity();
    X_WTorso.translation() = Eigen::Vector3d(0.08, -0.78, 1.25);
    for (const auto& name : boxes) {
      EXPECT_GT(world.body_distance(start, name, "table"), 0.01) << name;
      EXPECT_GT(world.shapes_distance({torso}, X_WTorso, name, world.body_pose(start, name)), 0.05)
          << name;
    }
    const Eigen::Vector3d shoulder(0.12, -0.88, 1.35);
    EXPECT_LT((end.X_WO[0].translation() - shoulder).norm(), 0.75) << "demo " << i;
    EXPECT_LT((start.X_WO[0].translation() - shoulder).norm(), 0.80) << "demo " << i;
    // Start on the table, end upright on the shelf floor, released.
    EXPECT_LT(world.body_distance(start, "bottle", "table"), 0.002);
    EXPECT_GT(world.body_distance(start, "bottle", "table"), -0.001);
    EXPECT_LT(world.body_distance(end, "bottle", "shelf_floor"), 0.002);
    EXPECT_GT(world.body_distance(end, "bottle", "shelf_floor"), -0.001);
    EXPECT_GT(end.X_WO[0].linear()(2, 2), std::cos(5.0 * kPi / 180.0));
    EXPECT_GT(world.distance(end, "right.index_distal", "bottle"), 0.02);
    EXPECT_GT(world.distance(end, "right.thumb_distal", "bottle"), 0.02);
    // Neither the bottle nor any link of either hand enters the door's boxes by more than 2 mm.
    for (double t = 0.0; t <= s->duration(); t += 0.05) {
      const TrueState st = s->state(t);
      for (const auto& name : boxes) {
        EXPECT_GT(world.body_distance(st, "bottle", name), -0.002)
            << "demo " << i << " t = " << t << ": bottle in " << name;
      }
      for (int h = 0; h < world.num_hands(); ++h) {
        const auto X_WL = world.links(st, h);
        for (const auto& name : boxes) {
          for (int l = 0; l < world.hand(h).num_links(); ++l) {
            EXPECT_GT(world.link_distance(X_WL, h, l, name, world.body_pose(st, name)), -0.002)
                << "demo " << i << " t = " << t << ": " << world.side(h) << "."
                << world.hand(h).links()[l].name << " in " << name;
          }
        }
      }
    }
    // The bottle rides rigidly with the right wrist from the carry to the end of the place.
    const auto& carry = s->segments()[segment_index(*s, "carry")];
    const auto& place = s->segments()[segment_index(*s, "place")];
    const TrueState c0 = s->state(carry.begin_s), c1 = s->state(place.end_s);
    const Eigen::Isometry3d X_a = c0.X_WWrist[0].inverse() * c0.X_WO[0];
    const Eigen::Isometry3d X_b = c1.X_WWrist[0].inverse() * c1.X_WO[0];
    EXPECT_LT((X_a.matrix() - X_b.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    // Lifted above the lip while entering the shelf: at the start of the place the bottle is
    // above the lip's top.
    const TrueState p0 = s->state(place.begin_s);
    EXPECT_GT(world.body_distance(p0, "bottle", "shelf_floor"),
              s->parameters().at("lip_height_m").get<double>() + 0.015);
  }
}

}  // namespace
}  // namespace dexpbd::capture::synth
