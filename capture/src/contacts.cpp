// Contact detection on demonstrations (capture/contacts.hpp).
#include "dexpbd/capture/contacts.hpp"

#include <algorithm>
#include <limits>
#include <tuple>

#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/mesh.hpp"

namespace dexpbd::capture {

namespace {

// Closest point to p on the segment [a, b].
Eigen::Vector3d closest_on_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double s = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return a + s * ab;
}

// Bounding sphere (centre in B, radius) of a body's distance shapes.
std::pair<Eigen::Vector3d, double> bounding_sphere(const core::WorldBody& body) {
  const std::vector<core::CollisionShape>& shapes = body.distance_shapes();
  if (shapes.empty()) return {Eigen::Vector3d::Zero(), 0.0};
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const core::CollisionShape& s : shapes) centre += s.p_BS;
  centre /= static_cast<double>(shapes.size());
  double radius = 0.0;
  for (const core::CollisionShape& s : shapes) {
    radius = std::max(radius, (s.p_BS - centre).norm() + s.radius);
  }
  return {centre, radius};
}

// Normal from b towards a of a (possibly penetrating) closest pair, in B.
Eigen::Vector3d pair_normal(const core::ShapeDistance& sd, const core::CollisionShape& a,
                            const Eigen::Isometry3d& X_BA, const core::CollisionShape& b) {
  const Eigen::Vector3d d = sd.p_WA - sd.p_WB;
  if (d.norm() > 1e-9) return sd.distance > 0.0 ? d.normalized() : (-d).normalized();
  const core::ShapeContact pc = core::penetration_depth(a, X_BA, b, Eigen::Isometry3d::Identity());
  return pc.colliding ? Eigen::Vector3d(-pc.nhat_AB_W) : Eigen::Vector3d::UnitZ();
}

}  // namespace

namespace {

// Radius of the thin capsule that stands for a capsule's axis segment [m].
constexpr double kAxisRadius = 1e-6;

// A capsule of `radius` around the segment p0-p1 (in the body frame B), posed at X_BC (axis z,
// centred), against the body's distance shapes with the body at the identity (the mesh-side
// witness point FCL reports is then in B whichever frame FCL means). `axis` is the same capsule
// with radius kAxisRadius and `capsule` the full one (both at the identity of their own frames).
//
// The signed distance of a capsule to a surface is the distance of its axis minus its radius, so
// one distance query of the axis (bounded by threshold + radius) answers separated and shallowly
// penetrating pairs alike, with exact witness points: the surface point q and the capsule's
// surface point a - radius * n towards it. Only when the axis itself reaches the surface does
// FCL's penetration query decide.
std::optional<ContactSample> capsule_contact_in_body(
    const core::CollisionShape& capsule, const core::CollisionShape& axis,
    const Eigen::Isometry3d& X_BC, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
    double radius, const core::WorldBody& body, const Eigen::Isometry3d& X_WB, double threshold) {
  const double capsule_bound = 0.5 * (p1 - p0).norm() + radius;
  const Eigen::Vector3d centre = 0.5 * (p0 + p1);
  const std::vector<core::CollisionShape>& pieces = body.distance_shapes();
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  // Axis distance bound: the contact threshold plus the radius.
  double upper = threshold + radius - kAxisRadius;
  std::optional<core::ShapeDistance> best;
  for (const core::CollisionShape& piece : pieces) {
    const double gap = (piece.p_BS - centre).norm() - piece.radius - capsule_bound;
    if (gap >= upper - radius) continue;
    if (auto sd = core::shape_distance_below(axis, X_BC, piece, I, upper)) {
      best = sd;
      upper = sd->distance;
    }
  }
  if (!best) return std::nullopt;
  ContactSample c;
  if (best->distance > 1e-7) {
    const Eigen::Vector3d p_BQ = best->p_WB;
    const Eigen::Vector3d on_axis = closest_on_segment(p0, p1, p_BQ);
    const Eigen::Vector3d nhat_BA_B = (on_axis - p_BQ).normalized();
    c.distance = (on_axis - p_BQ).norm() - radius;
    if (c.distance >= threshold) return std::nullopt;
    c.p_WB = X_WB * p_BQ;
    c.p_WA = X_WB * (on_axis - radius * nhat_BA_B);
    c.nhat_BA_W = X_WB.linear() * nhat_BA_B;
    return c;
  }
  // The axis reaches the surface: deepest penetration of the full capsule.
  core::ShapeContact deepest;
  for (const core::CollisionShape& piece : pieces) {
    const double gap = (piece.p_BS - centre).norm() - piece.radius - capsule_bound;
    if (gap > 0.0) continue;
    const core::ShapeContact pc = core::penetration_depth(capsule, X_BC, piece, I);
    if (pc.colliding && pc.penetration_depth >= deepest.penetration_depth) deepest = pc;
  }
  c.distance = -deepest.penetration_depth;
  c.nhat_BA_W = deepest.colliding ? Eigen::Vector3d(-(X_WB.linear() * deepest.nhat_AB_W))
                                  : Eigen::Vector3d(X_WB.linear() * Eigen::Vector3d::UnitZ());
  // Witness points: the deepest contact point -/+ half the depth along the normal.
  const Eigen::Vector3d half = 0.5 * deepest.penetration_depth * c.nhat_BA_W;
  c.p_WA = X_WB * deepest.p_W - half;
  c.p_WB = X_WB * deepest.p_W + half;
  return c;
}

// Pose (in B) of a capsule shape frame whose axis runs from p0 to p1 (in B).
Eigen::Isometry3d capsule_frame(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1) {
  const Eigen::Vector3d d = p1 - p0;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  if (d.norm() > 1e-9) {
    X_BC.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
  }
  X_BC.translation() = 0.5 * (p0 + p1);
  return X_BC;
}

// An object resting on (or above) the table: the distance to the table's box is the height of
// the object's lowest point above the top plane when that point lies over the top (every point of
// the table is below the plane). nullopt when this does not decide it (FCL then answers);
// `far` is set when the whole object is higher than the threshold above the plane.
std::optional<ContactSample> above_table_contact(const std::vector<Eigen::Vector3d>& hull_O,
                                                 const Eigen::Isometry3d& X_WO,
                                                 const core::SceneTable& table, double threshold,
                                                 bool& far) {
  far = false;
  const Eigen::Isometry3d X_TO = table.X_WT.inverse() * X_WO;
  double lowest = std::numeric_limits<double>::infinity();
  Eigen::Vector3d p_TLow = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : hull_O) {
    const Eigen::Vector3d p_T = X_TO * p;
    if (p_T.z() < lowest) {
      lowest = p_T.z();
      p_TLow = p_T;
    }
  }
  if (lowest >= threshold) {
    far = true;
    return std::nullopt;
  }
  const bool over_top =
      std::abs(p_TLow.x()) <= 0.5 * table.size.x() && std::abs(p_TLow.y()) <= 0.5 * table.size.y();
  if (!over_top || lowest < -0.5 * table.size.z()) return std::nullopt;
  ContactSample c;
  c.distance = lowest;
  c.p_WA = table.X_WT * p_TLow;
  c.p_WB = table.X_WT * Eigen::Vector3d(p_TLow.x(), p_TLow.y(), 0.0);
  c.nhat_BA_W = table.X_WT.linear().col(2);
  return c;
}

}  // namespace

std::optional<ContactSample> capsule_body_contact(const Eigen::Vector3d& p0_W,
                                                  const Eigen::Vector3d& p1_W, double radius,
                                                  const core::WorldBody& body,
                                                  const Eigen::Isometry3d& X_WB, double threshold) {
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  const Eigen::Vector3d p0 = X_BW * p0_W, p1 = X_BW * p1_W;
  const double length = (p1 - p0).norm();
  const core::CollisionShape capsule = core::make_collision_shape(
      {core::Shape::capsule(radius, length), Eigen::Isometry3d::Identity(), "segment"});
  const core::CollisionShape axis = core::make_collision_shape(
      {core::Shape::capsule(kAxisRadius, length), Eigen::Isometry3d::Identity(), "axis"});
  return capsule_contact_in_body(capsule, axis, capsule_frame(p0, p1), p0, p1, radius, body, X_WB,
                                 threshold);
}

std::optional<ContactSample> body_body_contact(const core::WorldBody& a,
                                               const Eigen::Isometry3d& X_WA,
                                               const core::WorldBody& b,
                                               const Eigen::Isometry3d& X_WB, double threshold) {
  const Eigen::Isometry3d X_BA = X_WB.inverse() * X_WA;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  core::ShapeDistance best;
  best.distance = threshold;
  const core::CollisionShape* best_a = nullptr;
  const core::CollisionShape* best_b = nullptr;
  for (const core::CollisionShape& sa : a.distance_shapes()) {
    const Eigen::Vector3d p_BSa = X_BA * sa.p_BS;
    for (const core::CollisionShape& sb : b.distance_shapes()) {
      const double gap = (p_BSa - sb.p_BS).norm() - sa.radius - sb.radius;
      if (gap >= best.distance) continue;
      if (auto sd = core::shape_distance_below(sa, X_BA, sb, I, best.distance)) {
        best = *sd;
        best_a = &sa;
        best_b = &sb;
      }
    }
  }
  if (best_a == nullptr) return std::nullopt;
  ContactSample c;
  c.distance = best.distance;
  c.p_WA = X_WB * best.p_WA;
  c.p_WB = X_WB * best.p_WB;
  c.nhat_BA_W = X_WB.linear() * pair_normal(best, *best_a, X_BA, *best_b);
  return c;
}

std::vector<ContactSample> compute_contacts(const Demonstration& demo,
                                            const std::vector<core::SceneObstacle>& obstacles,
                                            core::ObjectLibrary& objects,
                                            const ContactOptions& options) {
  DEXPBD_DEMAND(options.threshold >= 0.0, "contact threshold must be >= 0");
  const std::size_t n = demo.num_samples();
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();

  // Objects: shapes in O, posed per sample.
  struct MovingBody {
    core::WorldBody body;
    Eigen::Vector3d p_OS;  // bounding sphere centre in O
    double radius;
    const ObjectTrack* track;
    std::vector<Eigen::Vector3d> hull_O;  // convex hull vertices of the mesh (table fast path)
  };
  std::vector<MovingBody> moving;
  for (const ObjectTrack& o : demo.objects) {
    const std::shared_ptr<const core::ObjectModel> model = objects.get(o.object_id);
    core::WorldBody body = core::make_object_body(o.name, *model, I);
    const auto [centre, radius] = bounding_sphere(body);
    std::vector<Eigen::Vector3d> hull = core::convex_hull(model->mesh->vertices).vertices;
    if (hull.empty()) hull = model->mesh->vertices;  // flat: every vertex
    moving.push_back({std::move(body), centre, radius, &o, std::move(hull)});
  }
  // Static environment: table and obstacles at their poses.
  std::vector<core::WorldBody> environment;
  if (demo.table) environment.push_back(core::make_table_body(*demo.table, "table"));
  for (const core::SceneObstacle& o : obstacles) {
    if (o.kind == core::SceneObstacle::Kind::kBox) {
      environment.push_back(core::make_box_body(o.name, o.size, o.X_WO));
    } else {
      core::MeshLoadOptions load;
      load.scale = o.mesh_scale;
      auto mesh = std::make_shared<const core::TriangleMesh>(core::load_mesh(o.mesh, load));
      environment.push_back(core::make_mesh_body(o.name, mesh, o.X_WO, o.mesh));
    }
  }

  // Hands with joint angles: capsules of the hand model's links.
  struct HandCapsule {
    int link;
    Eigen::Isometry3d X_LC;  // capsule shape frame in the link frame
    double half_length, radius;
    core::CollisionShape shape;  // at the identity of its own frame
    core::CollisionShape axis;   // the same with radius kAxisRadius
    std::string name;
  };
  struct HandGeometry {
    const HandTrack* track;
    core::KinematicModel model;
    std::vector<HandCapsule> capsules;
  };
  std::vector<HandGeometry> hands;
  if (options.hand_object) {
    for (const HandTrack& h : demo.hands) {
      if (h.q.empty() || h.X_WWrist.empty()) continue;  // keypoint recordings: no hand model
      core::HumanHandParameters parameters = h.hand;
      parameters.name_prefix.clear();
      HandGeometry g{&h, core::build_human_hand(parameters), {}};
      for (int l = 0; l < g.model.num_links(); ++l) {
        const core::Link& link = g.model.links()[static_cast<std::size_t>(l)];
        for (const core::PlacedShape& s : link.collision) {
          if (s.shape.kind != core::ShapeKind::kCapsule) continue;
          g.capsules.push_back(
              {l, s.X_BG, 0.5 * s.shape.length, s.shape.radius,
               core::make_collision_shape({s.shape, I, link.name}),
               core::make_collision_shape(
                   {core::Shape::capsule(kAxisRadius, s.shape.length), I, link.name + ":axis"}),
               h.name + "." + link.name});
        }
      }
      hands.push_back(std::move(g));
    }
  }

  std::vector<ContactSample> contacts;
  const auto add = [&](std::optional<ContactSample> c, std::size_t k, const std::string& a,
                       const std::string& b) {
    if (!c) return;
    c->sample = static_cast<int>(k);
    c->a = a;
    c->b = b;
    contacts.push_back(std::move(*c));
  };
  std::vector<core::KinematicData> data;
  for (const HandGeometry& g : hands) data.emplace_back(g.model);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t h = 0; h < hands.size(); ++h) {
      const HandGeometry& g = hands[h];
      if (!g.track->q_valid[k] || !g.track->wrist_valid[k]) continue;
      data[h].X_WRoot = g.track->X_WWrist[k];
      core::forward_kinematics(g.model, data[h], g.track->q[k]);
      for (const HandCapsule& c : g.capsules) {
        const Eigen::Isometry3d X_WC = data[h].X_WL[static_cast<std::size_t>(c.link)] * c.X_LC;
        const double bound = c.half_length + c.radius;
        for (const MovingBody& m : moving) {
          if (!m.track->valid[k]) continue;
          const Eigen::Isometry3d& X_WO = m.track->X_WO[k];
          if ((X_WO * m.p_OS - X_WC.translation()).norm() - m.radius - bound >= options.threshold) {
            continue;
          }
          const Eigen::Isometry3d X_OC = X_WO.inverse() * X_WC;
          const Eigen::Vector3d axis = X_OC.linear().col(2) * c.half_length;
          add(capsule_contact_in_body(c.shape, c.axis, X_OC, X_OC.translation() - axis,
                                      X_OC.translation() + axis, c.radius, m.body, X_WO,
                                      options.threshold),
              k, c.name, m.track->name);
        }
      }
    }
    for (std::size_t i = 0; i < moving.size(); ++i) {
      const MovingBody& mi = moving[i];
      if (!mi.track->valid[k]) continue;
      const Eigen::Isometry3d& X_WOi = mi.track->X_WO[k];
      if (options.object_object) {
        for (std::size_t j = i + 1; j < moving.size(); ++j) {
          const MovingBody& mj = moving[j];
          if (!mj.track->valid[k]) continue;
          const Eigen::Isometry3d& X_WOj = mj.track->X_WO[k];
          if ((X_WOi * mi.p_OS - X_WOj * mj.p_OS).norm() - mi.radius - mj.radius >
              options.threshold) {
            continue;
          }
          add(body_body_contact(mi.body, X_WOi, mj.body, X_WOj, options.threshold), k,
              mi.track->name, mj.track->name);
        }
      }
      if (options.object_environment) {
        for (std::size_t e = 0; e < environment.size(); ++e) {
          const core::WorldBody& body = environment[e];
          if (demo.table && e == 0) {
            bool far = false;
            auto c = above_table_contact(mi.hull_O, X_WOi, *demo.table, options.threshold, far);
            if (far) continue;
            if (c) {
              add(std::move(c), k, mi.track->name, body.name);
              continue;
            }
          }
          add(body_body_contact(mi.body, X_WOi, body, body.X_WB, options.threshold), k,
              mi.track->name, body.name);
        }
      }
    }
  }
  std::stable_sort(contacts.begin(), contacts.end(),
                   [](const ContactSample& x, const ContactSample& y) {
                     return std::tie(x.sample, x.a, x.b) < std::tie(y.sample, y.a, y.b);
                   });
  return contacts;
}

}  // namespace dexpbd::capture
