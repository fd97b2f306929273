// Collision checking on the model/data split, with FCL 0.7 as the narrow phase: the robot
// against itself (adjacent links and the model's allowed-collision list excluded), against the
// static bodies of a scene (table, objects, obstacles); distance and penetration-depth queries;
// a certified continuous check of a straight joint-space motion. See docs/collision.md.
//
//  - CollisionModel (immutable, shared between threads): FCL geometry and bounding volumes of
//    every link collision shape, the self pairs to test, lever arms for motion bounds.
//  - CollisionWorld (immutable once built): the static bodies of a scene.
//  - CollisionData (one per thread): link and body poses, FCL request/result objects and every
//    buffer the queries need. Queries on poses already computed do not allocate, except inside
//    FCL's own narrow phase (libccd objects, Convex support walks).
//
// The broad phase is our own: bounding spheres per link and per shape, oriented boxes per
// shape, exact box-box (separating axes) and sphere-sphere shortcuts; FCL runs only for pairs
// whose bounding volumes overlap.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/core/geometry.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/mesh.hpp"
#include "dexpbd/core/model.hpp"

namespace dexpbd::core {

class ObjectLibrary;
struct ObjectModel;
struct Scene;
struct SceneTable;

namespace internal {
struct FclGeometry;       // owns the fcl::CollisionGeometryd (collision_internal.hpp)
struct CollisionScratch;  // FCL requests/results and query buffers
}  // namespace internal

// ---------------------------------------------------------------------------------------------
// Shapes

/// How a mesh that is not flagged convex (Shape::mesh_is_convex) becomes collision geometry.
/// Either way, a closed mesh whose volume equals its hull's (within 0.1%) is recognised as
/// convex and becomes an fcl::Convex.
enum class MeshCollisionMode {
  kBvh,         ///< its triangles in an OBBRSS bounding-volume hierarchy (the exact surface:
                ///< a shape wholly inside a closed BVH mesh touches no triangle, no contact)
  kConvexHull,  ///< its convex hull (conservative: never misses a contact; faster)
};

/// One collision shape ready for queries: a shape placed in the frame B of the body that
/// carries it (a link, a world body), its FCL geometry and its bounding volumes.
/// Convex meshes become an fcl::Convex of their convex hull (so a "convex" mesh that is a
/// triangle soup is still a coherent polytope), other meshes follow MeshCollisionMode.
struct CollisionShape {
  std::string name;  ///< label for reports (PlacedShape::name, else "<kind>:<index>")
  ShapeKind kind = ShapeKind::kSphere;
  bool convex = true;                                      ///< false only for a mesh kept as a BVH
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  ///< shape frame G in body frame B
  /// Bounding sphere: centre in B [m] and radius [m].
  Eigen::Vector3d p_BS = Eigen::Vector3d::Zero();
  double radius = 0.0;
  /// Oriented bounding box in G: centre p_GC and half extents along G's axes [m]. For a box
  /// shape it is the box itself.
  Eigen::Vector3d p_GC = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  std::shared_ptr<const internal::FclGeometry> geometry;  ///< shared, immutable
};

/// Builds the FCL geometry and bounding volumes of a placed shape (X_BG = placed.X_BG).
/// Throws InputError (where = `where`, or the shape's mesh path) for a non-positive dimension
/// or an empty mesh.
CollisionShape make_collision_shape(const PlacedShape& placed,
                                    MeshCollisionMode mode = MeshCollisionMode::kBvh,
                                    const std::string& where = {});

/// Convex hull of a point set as an outward, counter-clockwise triangle mesh holding only the
/// hull's vertices. Returns an empty mesh when the points do not span a volume (fewer than
/// four points, or all within ~1e-9 relative of a plane).
TriangleMesh convex_hull(const std::vector<Eigen::Vector3d>& points);

/// Contact between two shapes. The normal is a unit vector pointing from shape A into shape B.
struct ShapeContact {
  bool colliding = false;
  double penetration_depth = 0.0;                 ///< [m], >= 0 (0 when not colliding)
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< contact point in world [m]
  Eigen::Vector3d nhat_AB_W = Eigen::Vector3d::UnitZ();
};

/// Signed distance between two shapes: positive separation, or minus the penetration depth.
struct ShapeDistance {
  double distance = std::numeric_limits<double>::infinity();  ///< [m]
  /// Closest points in world [m]; when penetrating, witness points of the penetration
  /// (contact point -/+ half the depth along the normal).
  Eigen::Vector3d p_WA = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
};

/// Generic entry points for two standalone shapes; X_WA, X_WB are the poses of the frames the
/// shapes are placed in (each shape's X_BG is applied on top). Thread-safe; they allocate
/// their FCL request/result on every call (use CollisionData queries in hot loops).
bool shapes_collide(const CollisionShape& a, const Eigen::Isometry3d& X_WA, const CollisionShape& b,
                    const Eigen::Isometry3d& X_WB);
/// Penetration depth, deepest contact point and normal (FCL contacts; box-box and
/// sphere-sphere are exact, other pairs come from libccd's MPR/EPA to ~1e-6 m).
ShapeContact penetration_depth(const CollisionShape& a, const Eigen::Isometry3d& X_WA,
                               const CollisionShape& b, const Eigen::Isometry3d& X_WB);
ShapeDistance shape_distance(const CollisionShape& a, const Eigen::Isometry3d& X_WA,
                             const CollisionShape& b, const Eigen::Isometry3d& X_WB);
/// shape_distance when the distance is below `upper` [m], nullopt otherwise. Much faster for
/// meshes far apart: FCL prunes its BVH traversal with the bound.
std::optional<ShapeDistance> shape_distance_below(const CollisionShape& a,
                                                  const Eigen::Isometry3d& X_WA,
                                                  const CollisionShape& b,
                                                  const Eigen::Isometry3d& X_WB, double upper);

// ---------------------------------------------------------------------------------------------
// Robot

struct CollisionModelOptions {
  MeshCollisionMode non_convex_meshes = MeshCollisionMode::kBvh;
  /// Links rigidly attached to the robot root (no movable joint between) cannot change their
  /// contact with static world bodies, so by default they are not checked against the world
  /// (a base standing on the table is not a collision). Set true to check them anyway.
  bool check_fixed_links_against_world = false;
};

/// Immutable collision description of a robot, built once from a KinematicModel.
class CollisionModel {
 public:
  /// Builds FCL geometry for every link collision shape. Throws InputError naming the link
  /// and shape for invalid geometry. Precondition: kinematics is not null.
  explicit CollisionModel(std::shared_ptr<const KinematicModel> kinematics,
                          const CollisionModelOptions& options = {});

  const KinematicModel& kinematics() const { return *kinematics_; }
  const std::shared_ptr<const KinematicModel>& kinematics_ptr() const { return kinematics_; }
  const CollisionModelOptions& options() const { return options_; }

  /// All link shapes, grouped by link: link L owns shapes [first_shape(L), first_shape(L+1)).
  const std::vector<CollisionShape>& shapes() const { return shapes_; }
  int num_shapes() const { return static_cast<int>(shapes_.size()); }
  int first_shape(int link) const { return shape_begin_[link]; }
  int end_shape(int link) const { return shape_begin_[link + 1]; }
  int shape_link(int shape) const { return shape_link_[shape]; }
  bool has_geometry(int link) const { return shape_begin_[link] != shape_begin_[link + 1]; }

  /// Links with geometry, in link order.
  const std::vector<int>& collision_links() const { return collision_links_; }
  /// Links with geometry checked against the world (see CollisionModelOptions).
  const std::vector<int>& world_links() const { return world_links_; }
  /// Link pairs (a < b) tested for self collision: links with geometry, minus
  /// KinematicModel::collision_disabled, minus pairs on the same rigid body.
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }

  /// Bounding sphere of a link's shapes: centre in L [m] and radius [m] (0 without geometry).
  const Eigen::Vector3d& link_sphere_center(int link) const { return link_center_[link]; }
  double link_sphere_radius(int link) const { return link_radius_[link]; }

  /// Lever arm [m] of support joint k of a link (k indexes support_joints(link)): an upper
  /// bound, over all configurations, of the distance from that joint's origin to any point
  /// of the link's geometry (1 for a prismatic joint, whose motion translates points 1:1).
  double lever_arm(int link, int k) const { return levers_[lever_begin_[link] + k]; }
  /// Number of leading support joints two links share (motions of those joints move both
  /// links rigidly together). Indexed like self_pairs().
  int shared_support(int pair) const { return shared_support_[pair]; }

 private:
  std::shared_ptr<const KinematicModel> kinematics_;
  CollisionModelOptions options_;
  std::vector<CollisionShape> shapes_;
  std::vector<int> shape_begin_;  // num_links + 1
  std::vector<int> shape_link_;
  std::vector<int> collision_links_, world_links_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::vector<int> shared_support_;
  std::vector<Eigen::Vector3d> link_center_;
  std::vector<double> link_radius_;
  std::vector<double> levers_;
  std::vector<int> lever_begin_;  // num_links + 1
};

// ---------------------------------------------------------------------------------------------
// World

enum class WorldBodyKind { kTable, kObject, kObstacle };
std::string to_string(WorldBodyKind kind);

/// A static body of the world. Its default pose is X_WB; per-thread poses live in
/// CollisionData (set_body_pose), so later stages can move objects without rebuilding.
struct WorldBody {
  std::string name;
  WorldBodyKind kind = WorldBodyKind::kObstacle;
  std::string object_id;  ///< object library id (objects only)
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  /// Shapes for collision checks (objects: their convex pieces).
  std::vector<CollisionShape> collision;
  /// Shapes for distance queries (objects: the full mesh as a BVH); empty = use collision.
  std::vector<CollisionShape> distance;
  /// Bounding sphere of all the shapes, in B (filled by CollisionWorld::add_body).
  Eigen::Vector3d p_BS = Eigen::Vector3d::Zero();
  double radius = 0.0;

  const std::vector<CollisionShape>& distance_shapes() const {
    return distance.empty() ? collision : distance;
  }
};

/// A box body; `size` full extents [m], the box centred at the body origin.
WorldBody make_box_body(const std::string& name, const Eigen::Vector3d& size,
                        const Eigen::Isometry3d& X_WB,
                        WorldBodyKind kind = WorldBodyKind::kObstacle);
/// The scene table: a box whose top surface is centred at X_WT (body frame = X_WT).
WorldBody make_table_body(const SceneTable& table, const std::string& name = "table");
/// An object: convex pieces for collision (the hull of the full mesh when it has none), the
/// full mesh as a BVH for distances. Body frame = object frame O.
WorldBody make_object_body(const std::string& name, const ObjectModel& object,
                           const Eigen::Isometry3d& X_WO);
/// A mesh obstacle kept as a BVH.
WorldBody make_mesh_body(const std::string& name, std::shared_ptr<const TriangleMesh> mesh,
                         const Eigen::Isometry3d& X_WB, const std::filesystem::path& path = {});

/// The static bodies of a scene. Built (add_body) before any CollisionData is made for it;
/// immutable and shareable between threads afterwards.
class CollisionWorld {
 public:
  /// Adds a body, computes its bounding sphere and returns its index. Throws InputError for
  /// a duplicate or empty name or a body without shapes.
  int add_body(WorldBody body);
  const std::vector<WorldBody>& bodies() const { return bodies_; }
  const WorldBody& body(int index) const { return bodies_[index]; }
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  std::optional<int> find_body(const std::string& name) const;

 private:
  std::vector<WorldBody> bodies_;
};

/// Table, objects (via the library) and obstacles (meshes resolved with Scene::resolve and
/// loaded with their scale). The robot is not part of the world. InputError from the object
/// library or mesh loader names the missing object or file.
CollisionWorld build_collision_world(const Scene& scene, ObjectLibrary& objects);
/// Same, with an ObjectLibrary rooted at objects_root (a datasets/objects folder).
CollisionWorld build_collision_world(const Scene& scene, const std::filesystem::path& objects_root);

// ---------------------------------------------------------------------------------------------
// Per-thread workspace

/// Per-thread workspace for one (CollisionModel, CollisionWorld) pair. Sized at construction;
/// the model and world must outlive it and must not change while it exists.
struct CollisionData {
  CollisionData(const CollisionModel& model, const CollisionWorld& world);
  ~CollisionData();
  CollisionData(CollisionData&&) noexcept;
  CollisionData& operator=(CollisionData&&) noexcept;
  CollisionData(const CollisionData&) = delete;
  CollisionData& operator=(const CollisionData&) = delete;

  /// FK workspace used by update_poses(q) and check_motion. Set kinematics.X_WRoot to the
  /// robot base pose (SceneRobot::X_WB) before querying.
  KinematicData kinematics;
  /// World pose of every robot shape frame G and bounding-sphere centre (after update_poses).
  std::vector<Eigen::Isometry3d> X_WG;
  std::vector<Eigen::Vector3d> p_WS;
  /// World centre of every link's bounding sphere.
  std::vector<Eigen::Vector3d> p_WLink;
  /// Pose of every world body (defaults: WorldBody::X_WB); change with set_body_pose.
  std::vector<Eigen::Isometry3d> X_WB;
  /// Whether a world body takes part in queries (default: all).
  std::vector<char> body_enabled;
  /// Link-body pairs excluded from queries (e.g. a hand holding an object), num_links x
  /// num_bodies, row-major; change with set_link_body_allowed.
  std::vector<char> link_body_allowed;
  /// World pose of each body's collision and distance shapes and their sphere centres.
  std::vector<std::vector<Eigen::Isometry3d>> X_WG_body, X_WG_body_distance;
  std::vector<std::vector<Eigen::Vector3d>> p_WS_body, p_WS_body_distance;
  std::vector<Eigen::Vector3d> p_WBodySphere;

  std::unique_ptr<internal::CollisionScratch> scratch;
};

/// Runs forward kinematics at q (size num_dofs) into data.kinematics and updates every shape
/// pose. Does not allocate.
void update_poses(const CollisionModel& model, CollisionData& data,
                  const Eigen::Ref<const Eigen::VectorXd>& q);
/// Updates the shape poses from data.kinematics.X_WL (when the caller ran FK itself).
void update_shape_poses(const CollisionModel& model, CollisionData& data);
/// Moves a world body (per thread). Precondition: 0 <= body < num_bodies.
void set_body_pose(const CollisionWorld& world, CollisionData& data, int body,
                   const Eigen::Isometry3d& X_WB);
void set_body_enabled(CollisionData& data, int body, bool enabled);
void set_link_body_allowed(const CollisionModel& model, CollisionData& data, int link, int body,
                           bool allowed);

// ---------------------------------------------------------------------------------------------
// Queries (on the poses in data)

struct CollisionOptions {
  bool self = true;   ///< check robot self collision
  bool world = true;  ///< check robot against world bodies
  /// Safety margin [m] >= 0: pairs closer than this also count as colliding. Positive values
  /// cost a distance query for each pair whose bounding volumes come within the margin.
  double padding = 0.0;
};

enum class PairKind { kSelf, kWorld };
std::string to_string(PairKind kind);

/// A pair of a robot link and another link (kSelf) or a world body (kWorld).
struct PairRef {
  PairKind kind = PairKind::kWorld;
  int link = -1;   ///< robot link
  int other = -1;  ///< link (kSelf) or world body index (kWorld)
};

/// Names a pair member: link names or the body name.
std::string pair_name_a(const CollisionModel& model, const PairRef& pair);
std::string pair_name_b(const CollisionModel& model, const CollisionWorld& world,
                        const PairRef& pair);

/// Fast early-exit check, self + world: the planner's validity check. Does not allocate
/// outside FCL.
bool in_collision(const CollisionModel& model, const CollisionWorld& world, CollisionData& data,
                  const CollisionOptions& options = {});
/// update_poses(q) then in_collision.
bool in_collision(const CollisionModel& model, const CollisionWorld& world, CollisionData& data,
                  const Eigen::Ref<const Eigen::VectorXd>& q, const CollisionOptions& options = {});

struct CollidingPair {
  PairRef pair;
  std::string name_a, name_b;                            ///< link / body names
  std::string shape_a, shape_b;                          ///< the deepest-contact shapes
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();         ///< deepest contact point, world [m]
  Eigen::Vector3d nhat_AB_W = Eigen::Vector3d::UnitZ();  ///< unit normal from a into b
  /// [m]; > 0 penetrating, <= 0 separated by -depth but within CollisionOptions::padding.
  double penetration_depth = 0.0;
};

struct CollisionReport {
  bool in_collision = false;
  std::vector<CollidingPair> pairs;  ///< one entry per colliding link/link or link/body pair
  int narrowphase_calls = 0;
};

/// Every colliding pair with its deepest contact (world pairs first, then self pairs).
CollisionReport collide_all(const CollisionModel& model, const CollisionWorld& world,
                            CollisionData& data, const CollisionOptions& options = {});

struct DistanceOptions {
  bool self = true;
  bool world = true;
  /// Objects: distance to the full mesh (BVH) instead of the convex pieces used for collision.
  bool world_full_mesh = true;
  /// Pairs whose bounding volumes are farther than this [m] are not computed; a result with
  /// no pair within it has found = false.
  double max_distance = std::numeric_limits<double>::infinity();
};

struct ClosestPair {
  bool found = false;
  PairRef pair;
  int shape_a = -1;  ///< index into CollisionModel::shapes()
  int shape_b = -1;  ///< index into shapes() (kSelf) or into the body's shapes (kWorld)
  double distance = std::numeric_limits<double>::infinity();  ///< signed [m]
  Eigen::Vector3d p_WA = Eigen::Vector3d::Zero();             ///< closest point on a, world [m]
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();             ///< closest point on b, world [m]
};

struct DistanceReport {
  ClosestPair world;      ///< minimum robot-world signed distance
  ClosestPair self;       ///< minimum self signed distance
  int exact_queries = 0;  ///< FCL distance calls after bounding-volume pruning
};

/// Minimum signed distances robot-world and robot-self, with closest points and pairs.
/// Branch and bound on bounding spheres/boxes: FCL runs only for pairs that may beat the best
/// distance found so far.
DistanceReport distance(const CollisionModel& model, const CollisionWorld& world,
                        CollisionData& data, const DistanceOptions& options = {});

/// Signed distance of one pair (minimum over the pair's shapes).
ClosestPair pair_distance(const CollisionModel& model, const CollisionWorld& world,
                          CollisionData& data, const PairRef& pair,
                          const DistanceOptions& options = {});
/// Deepest penetration of one pair: 0 when the pair is not in contact.
ShapeContact pair_penetration(const CollisionModel& model, const CollisionWorld& world,
                              CollisionData& data, const PairRef& pair);

// ---------------------------------------------------------------------------------------------
// Continuous check

struct MotionCheckOptions {
  bool self = true;
  bool world = true;
  /// [m], precondition > 0: a pair found closer than this counts as colliding; a kFree
  /// motion keeps every pair at least clearance / 2 apart. It bounds the number of steps
  /// (each advances at least clearance / (2 * motion bound)).
  double clearance = 1e-4;
  /// Step limit; reaching it gives status kStepLimit (the motion is not certified).
  int max_steps = 20000;
};

enum class MotionStatus {
  kFree,       ///< certified collision-free for every t in [0, 1]
  kCollision,  ///< a pair comes within clearance at t
  kStepLimit,  ///< max_steps reached before t = 1; motion not certified
};
std::string to_string(MotionStatus status);

struct ContinuousResult {
  MotionStatus status = MotionStatus::kFree;
  /// kCollision: the first fraction at which a pair is within clearance (the motion is
  /// certified free on [0, t)); kFree: 1; kStepLimit: how far it was certified.
  double t = 1.0;
  PairRef pair;                ///< the colliding pair (kCollision)
  double pair_distance = 0.0;  ///< its signed distance at t [m]
  Eigen::VectorXd q;           ///< configuration at t
  int steps = 0;               ///< forward-kinematics evaluations
  int distance_queries = 0;    ///< pair distance evaluations (after bounding-sphere pruning)
};

/// Conservative advancement along q(t) = q0 + t (q1 - q0), t in [0, 1] (continuous joints
/// are not wrapped). For a link, every point moves at most sum_j |dtheta_j| * lever_j over the
/// motion, joints j on its support path (for self pairs only joints not shared by both
/// links); each pair is certified until its distance could be used up, and is re-evaluated
/// then (docs/collision.md#continuous-check). No collision between q0 and q1 is missed. The motion
/// bound and the certification follow Schwarzer, Saha & Latombe (2005), "Adaptive dynamic collision
/// checking for single and multiple articulated robots in complex environments", IEEE Trans.
/// Robotics 21(3). Uses data.kinematics (and leaves the poses at the last evaluated configuration).
/// Objects are checked against their collision shapes (convex pieces).
ContinuousResult check_motion(const CollisionModel& model, const CollisionWorld& world,
                              CollisionData& data, const Eigen::Ref<const Eigen::VectorXd>& q0,
                              const Eigen::Ref<const Eigen::VectorXd>& q1,
                              const MotionCheckOptions& options = {});

}  // namespace dexpbd::core
