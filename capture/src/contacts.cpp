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
  const core::ShapeContact pc =
      core::penetration_depth(a, X_BA, b, Eigen::Isometry3d::Identity());
  return pc.colliding ? Eigen::Vector3d(-pc.nhat_AB_W) : Eigen::Vector3d::UnitZ();
}

}  // namespace

// The query runs in the body frame B with the body at the identity: the mesh-side witness
// point FCL reports is then in B whichever frame FCL means. The capsule-side point of a
// separated pair follows exactly from the body point: the capsule's surface point towards it.
std::optional<ContactSample> capsule_body_contact(const Eigen::Vector3d& p0_W,
                                                  const Eigen::Vector3d& p1_W, double radius,
                                                  const core::WorldBody& body,
                                                  const Eigen::Isometry3d& X_WB,
                                                  double threshold) {
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  const Eigen::Vector3d p0 = X_BW * p0_W, p1 = X_BW * p1_W;
  const Eigen::Vector3d d = p1 - p0;
  const double length = d.norm();
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  if (length > 1e-9) {
    X_BG.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
  }
  X_BG.translation() = 0.5 * (p0 + p1);
  const double capsule_bound = 0.5 * length + radius;

  std::optional<core::CollisionShape> capsule;
  core::ShapeDistance best;
  int best_piece = -1;
  const std::vector<core::CollisionShape>& pieces = body.distance_shapes();
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  for (int i = 0; i < static_cast<int>(pieces.size()); ++i) {
    const core::CollisionShape& piece = pieces[static_cast<std::size_t>(i)];
    const double gap = (piece.p_BS - X_BG.translation()).norm() - piece.radius - capsule_bound;
    if (gap > std::min(threshold, best.distance)) continue;
    if (!capsule) {
      capsule = core::make_collision_shape({core::Shape::capsule(radius, length), I, "segment"});
    }
    const core::ShapeDistance sd = core::shape_distance(*capsule, X_BG, piece, I);
    if (sd.distance < best.distance) {
      best = sd;
      best_piece = i;
    }
  }
  if (best_piece < 0 || best.distance >= threshold) return std::nullopt;
  ContactSample c;
  c.distance = best.distance;
  if (best.distance > 1e-9) {
    const Eigen::Vector3d p_BQ = best.p_WB;  // in B: the body sits at the identity
    const Eigen::Vector3d axis = closest_on_segment(p0, p1, p_BQ);
    const Eigen::Vector3d nhat_BA_B = (axis - p_BQ).normalized();
    c.p_WB = X_WB * p_BQ;
    c.p_WA = X_WB * (axis - radius * nhat_BA_B);
    c.nhat_BA_W = X_WB.linear() * nhat_BA_B;
  } else {
    const core::ShapeContact pc = core::penetration_depth(
        *capsule, X_BG, pieces[static_cast<std::size_t>(best_piece)], I);
    c.nhat_BA_W = pc.colliding ? Eigen::Vector3d(-(X_WB.linear() * pc.nhat_AB_W))
                               : Eigen::Vector3d(X_WB.linear() * Eigen::Vector3d::UnitZ());
    // Witness points: the deepest contact point -/+ half the depth along the normal.
    const Eigen::Vector3d half = 0.5 * pc.penetration_depth * c.nhat_BA_W;
    c.p_WA = X_WB * pc.p_W - half;
    c.p_WB = X_WB * pc.p_W + half;
  }
  return c;
}

std::optional<ContactSample> body_body_contact(const core::WorldBody& a,
                                               const Eigen::Isometry3d& X_WA,
                                               const core::WorldBody& b,
                                               const Eigen::Isometry3d& X_WB, double threshold) {
  const Eigen::Isometry3d X_BA = X_WB.inverse() * X_WA;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  core::ShapeDistance best;
  const core::CollisionShape* best_a = nullptr;
  const core::CollisionShape* best_b = nullptr;
  for (const core::CollisionShape& sa : a.distance_shapes()) {
    const Eigen::Vector3d p_BSa = X_BA * sa.p_BS;
    for (const core::CollisionShape& sb : b.distance_shapes()) {
      const double gap = (p_BSa - sb.p_BS).norm() - sa.radius - sb.radius;
      if (gap > std::min(threshold, best.distance)) continue;
      const core::ShapeDistance sd = core::shape_distance(sa, X_BA, sb, I);
      if (sd.distance < best.distance) {
        best = sd;
        best_a = &sa;
        best_b = &sb;
      }
    }
  }
  if (best_a == nullptr || best.distance >= threshold) return std::nullopt;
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
  };
  std::vector<MovingBody> moving;
  for (const ObjectTrack& o : demo.objects) {
    core::WorldBody body = core::make_object_body(o.name, *objects.get(o.object_id), I);
    const auto [centre, radius] = bounding_sphere(body);
    moving.push_back({std::move(body), centre, radius, &o});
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
    Eigen::Vector3d p_L0, p_L1;  // segment end points in the link frame
    double radius;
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
          const Eigen::Vector3d half(0.0, 0.0, 0.5 * s.shape.length);
          g.capsules.push_back(
              {l, s.X_BG * (-half), s.X_BG * half, s.shape.radius, h.name + "." + link.name});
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
        const Eigen::Isometry3d& X_WL = data[h].X_WL[static_cast<std::size_t>(c.link)];
        const Eigen::Vector3d p0 = X_WL * c.p_L0, p1 = X_WL * c.p_L1;
        const Eigen::Vector3d mid = 0.5 * (p0 + p1);
        const double bound = 0.5 * (p1 - p0).norm() + c.radius;
        for (const MovingBody& m : moving) {
          if (!m.track->valid[k]) continue;
          const Eigen::Isometry3d& X_WO = m.track->X_WO[k];
          if ((X_WO * m.p_OS - mid).norm() - m.radius - bound > options.threshold) continue;
          add(capsule_body_contact(p0, p1, c.radius, m.body, X_WO, options.threshold), k, c.name,
              m.track->name);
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
        for (const core::WorldBody& e : environment) {
          add(body_body_contact(mi.body, X_WOi, e, e.X_WB, options.threshold), k, mi.track->name,
              e.name);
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
