#include "dexpbd/planning/contact_projection.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <sstream>

#include "dexpbd/core/error.hpp"
#include "point_jacobian.hpp"

namespace dexpbd::planning {
namespace {

constexpr double kPi = 3.14159265358979323846;

void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw InputError(where, what);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// One contact constraint mapped onto the robot: the robot link of each side (-1 when the side
// is an object or the table) and the frame its normal region is expressed in (b's contact
// frame, as ConstraintEvaluator::evaluate(ContactConstraint) uses).
struct MappedContact {
  const constraints::ContactConstraint* c = nullptr;
  int link_a = -1, link_b = -1;
  constraints::ResolvedFrame normal_frame;
};

// An established contact held during later approaches: its closest points fixed on their links.
struct HeldContact {
  int link_a = -1, link_b = -1;
  Eigen::Vector3d p_La = Eigen::Vector3d::Zero(), p_Lb = Eigen::Vector3d::Zero();
};

// The robot link of a contact model, nullopt for objects and the table. The link is looked up
// in the hand map's links, as the evaluator's contact geometry does.
std::optional<int> robot_link(const constraints::ConstraintEvaluator& evaluator,
                              const std::string& model, const std::string& where) {
  if (model == "table") return std::nullopt;
  const auto dot = model.find('.');
  if (dot == std::string::npos) return std::nullopt;  // an object instance
  const std::string hand = model.substr(0, dot), link = model.substr(dot + 1);
  const core::HandCorrespondence* h = evaluator.hand_map().find(hand);
  require(h != nullptr, where, "no robot hand corresponds to human hand '" + hand + "'");
  const auto l = h->links.find(link);
  require(l != h->links.end(), where,
          "the hand map of '" + hand + "' maps no link '" + link + "' (contact geometry)");
  return evaluator.robot().link_index(l->second);
}

// The projection's working state: evaluator, collision workspace, moving dofs, Jacobian buffers.
class Worker {
 public:
  Worker(const ContactProjectionProblem& p, const ContactProjectionOptions& o)
      : p_(p),
        o_(o),
        robot_(p.evaluator->robot()),
        eval_data_(robot_),
        coll_(*p.collision_model, *p.collision_world),
        J6_(6, robot_.num_dofs()),
        rng_(o.seed) {
    const int n = robot_.num_dofs();
    if (p.dofs.empty()) {
      for (int i = 0; i < n; ++i) movable_.push_back(i);
    } else {
      movable_ = p.dofs;
      std::sort(movable_.begin(), movable_.end());
    }
    for (const core::Link& l : robot_.links()) link_frame_.push_back(robot_.frame_index(l.name));
    state_ = p.start;
    coll_.kinematics.X_WRoot = p.start.X_WRoot;
    // The collision world was built from a scene; the problem's object poses take precedence.
    for (const auto& [name, X_WO] : p.start.X_WO) {
      if (const auto body = p.collision_world->find_body(name)) {
        core::set_body_pose(*p.collision_world, coll_, *body, X_WO);
      }
    }
    if (p.start.table) {
      if (const auto body = p.collision_world->find_body("table")) {
        core::set_body_pose(*p.collision_world, coll_, *body, p.start.table->X_WT);
      }
    }
    for (const auto& [link, body] : p.allowed_contacts) {
      core::set_link_body_allowed(*p.collision_model, coll_, link,
                                  *p.collision_world->find_body(body), true);
    }
  }

  void enforce_limits(Eigen::VectorXd& q) const {
    for (int i = 0; i < q.size(); ++i) {
      if (robot_.dof_is_continuous(i)) {
        q[i] -= 2.0 * kPi * std::floor((q[i] + kPi) / (2.0 * kPi));
      } else {
        q[i] = std::clamp(q[i], robot_.lower_limits()[i], robot_.upper_limits()[i]);
      }
    }
  }

  // Linear velocity of the point p_W fixed on `link` per moving dof (3 x movable), from the FK
  // in coll_.kinematics; zero for link < 0 (a static body).
  Eigen::Matrix3Xd point_jacobian(int link, const Eigen::Vector3d& p_W) {
    Eigen::Matrix3Xd J = Eigen::Matrix3Xd::Zero(3, static_cast<int>(movable_.size()));
    if (link < 0) return J;
    const Eigen::Matrix3Xd Jv = internal::point_jacobian(
        robot_, coll_.kinematics, link_frame_[static_cast<std::size_t>(link)], p_W, J6_);
    for (std::size_t k = 0; k < movable_.size(); ++k)
      J.col(static_cast<int>(k)) = Jv.col(movable_[k]);
    return J;
  }

  // Angular velocity of `link` per moving dof (3 x movable); zero for link < 0.
  Eigen::Matrix3Xd angular_jacobian(int link) {
    Eigen::Matrix3Xd J = Eigen::Matrix3Xd::Zero(3, static_cast<int>(movable_.size()));
    if (link < 0) return J;
    core::frame_jacobian(robot_, coll_.kinematics, link_frame_[static_cast<std::size_t>(link)],
                         J6_);
    for (std::size_t k = 0; k < movable_.size(); ++k) {
      J.col(static_cast<int>(k)) = J6_.bottomRows<3>().col(movable_[k]);
    }
    return J;
  }

  // Damped least squares on the moving dofs, dq = J^T (J J^T + lambda^2 I)^-1 e (the
  // minimum-norm step for well-conditioned J; lambda bounds it near singularities), scaled so no
  // dof moves more than max_step; returned as a full-size q increment.
  Eigen::VectorXd dls(const Eigen::MatrixXd& J, const Eigen::VectorXd& e, double lambda,
                      double max_step) const {
    Eigen::MatrixXd A = J * J.transpose();
    A.diagonal().array() += lambda * lambda;
    Eigen::VectorXd step = J.transpose() * A.ldlt().solve(e);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > max_step) step *= max_step / largest;
    Eigen::VectorXd dq = Eigen::VectorXd::Zero(robot_.num_dofs());
    for (std::size_t k = 0; k < movable_.size(); ++k) dq[movable_[k]] = step[static_cast<int>(k)];
    return dq;
  }

  // Stage 1. Returns false (message set) when collisions remain.
  bool remove_penetration(ContactProjectionResult& r) {
    const auto& po = o_.penetration;
    for (int it = 0;; ++it) {
      core::update_poses(*p_.collision_model, coll_, state_.q);
      const core::CollisionReport report =
          core::collide_all(*p_.collision_model, *p_.collision_world, coll_, p_.collision_options);
      if (it == 0) {
        r.initial_collisions = static_cast<int>(report.pairs.size());
        for (const core::CollidingPair& c : report.pairs) {
          r.initial_max_depth = std::max(r.initial_max_depth, c.penetration_depth);
        }
      }
      if (!report.in_collision) return true;
      std::string colliding;
      for (const core::CollidingPair& c : report.pairs) {
        colliding += (colliding.empty() ? "" : ", ") + c.name_a + " - " + c.name_b + " (depth " +
                     fmt(c.penetration_depth) + " m)";
      }
      if (it >= po.max_iterations) {
        r.message = "penetration removal: still colliding after " + std::to_string(it) +
                    " iterations: " + colliding;
        return false;
      }
      // One row per pair: the separation speed along the normal (a moves along -n, away from
      // b) must remove the depth plus the margin. Only the normal component is constrained, so
      // the DLS step is the smallest motion that separates every pair to first order.
      const int m = static_cast<int>(report.pairs.size());
      Eigen::MatrixXd J(m, static_cast<int>(movable_.size()));
      Eigen::VectorXd e(m);
      for (int i = 0; i < m; ++i) {
        const core::CollidingPair& c = report.pairs[static_cast<std::size_t>(i)];
        const int other = c.pair.kind == core::PairKind::kSelf ? c.pair.other : -1;
        Eigen::Matrix3Xd Jrel = point_jacobian(c.pair.link, c.p_W);
        Jrel -= point_jacobian(other, c.p_W);
        J.row(i) = c.nhat_AB_W.transpose() * Jrel;
        e[i] = -(std::max(c.penetration_depth, 0.0) + po.margin);
        if (J.row(i).norm() < 1e-9) {
          r.message = "penetration removal: the moving dofs cannot separate " + c.name_a + " - " +
                      c.name_b + " (depth " + fmt(c.penetration_depth) + " m)";
          return false;
        }
      }
      state_.q += dls(J, e, po.damping, po.max_step);
      enforce_limits(state_.q);
      r.penetration_iterations = it + 1;
    }
  }

  constraints::ConstraintEvaluator::Evaluation evaluate(const constraints::ContactConstraint& c) {
    return p_.evaluator->evaluate(c, state_, eval_data_, false);
  }

  // Unit force direction for contact m: -n from the normal region, in world (a pushes into b).
  Eigen::Vector3d sample_direction(const MappedContact& m) {
    Eigen::Vector3d n = m.c->normal_region.sample(rng_);
    for (int k = 0; k < 100 && n.norm() < 1e-6; ++k) n = m.c->normal_region.sample(rng_);
    if (n.norm() < 1e-6) n = Eigen::Vector3d::UnitZ();  // region around the origin only
    n.normalize();
    const Eigen::Isometry3d X_WF = p_.evaluator->frame_pose(m.normal_frame, state_, eval_data_);
    return -(X_WF.linear() * n);
  }

  // Rows holding the established contacts' points fixed relative to each other.
  void held_rows(Eigen::MatrixXd& J, Eigen::VectorXd& e) {
    const int k = static_cast<int>(held_.size());
    const int base = static_cast<int>(J.rows());
    J.conservativeResize(base + 3 * k, Eigen::NoChange);
    e.conservativeResize(base + 3 * k);
    for (int i = 0; i < k; ++i) {
      const HeldContact& h = held_[static_cast<std::size_t>(i)];
      const auto world = [&](int link, const Eigen::Vector3d& p_L) -> Eigen::Vector3d {
        return link < 0 ? p_L : Eigen::Vector3d(coll_.kinematics.X_WL[link] * p_L);
      };
      J.middleRows(base + 3 * i, 3) = point_jacobian(h.link_a, world(h.link_a, h.p_La)) -
                                      point_jacobian(h.link_b, world(h.link_b, h.p_Lb));
      e.segment<3>(base + 3 * i).setZero();
    }
  }

  bool is_contact_pair(const MappedContact& m, const core::PairRef& pair) const {
    const std::string other = core::pair_name_b(*p_.collision_model, *p_.collision_world, pair);
    const auto names = [&](int link) {
      return link < 0 ? std::string() : robot_.links()[static_cast<std::size_t>(link)].name;
    };
    const std::string a = m.link_a < 0 ? m.c->a : names(m.link_a);
    const std::string b = m.link_b < 0 ? m.c->b : names(m.link_b);
    const std::string l = names(pair.link);
    return (l == a && other == b) || (l == b && other == a);
  }

  static bool add_blocker(std::vector<core::PairRef>& blockers, const core::PairRef& pair) {
    constexpr std::size_t kMaxBlockers = 16;  // bounds the retries without a rejected step
    for (const core::PairRef& b : blockers) {
      if (b.kind == pair.kind && b.link == pair.link && b.other == pair.other) return false;
    }
    if (blockers.size() >= kMaxBlockers) return false;
    blockers.push_back(pair);
    return true;
  }

  // One row per blocking pair closer than the approach's avoid distance: zero approach speed
  // along its closest-point normal (asking it to back off would fight the contact row when the
  // blocker sits on the same finger; holding it lets the other dofs carry the approach).
  void blocker_rows(const std::vector<core::PairRef>& blockers, Eigen::MatrixXd& J,
                    Eigen::VectorXd& e) {
    core::DistanceOptions options;
    options.world_full_mesh = false;  // the collision representation the CCD checks
    options.max_distance = o_.approach.avoid_distance;
    for (const core::PairRef& pair : blockers) {
      const core::ClosestPair cp =
          core::pair_distance(*p_.collision_model, *p_.collision_world, coll_, pair, options);
      if (!cp.found || cp.distance > o_.approach.avoid_distance) continue;
      const Eigen::Vector3d diff = cp.p_WA - cp.p_WB;
      if (diff.norm() < 1e-9) continue;  // touching: no normal
      const Eigen::Vector3d n =
          cp.distance >= 0.0 ? diff.normalized() : Eigen::Vector3d(-diff.normalized());
      const int other = pair.kind == core::PairKind::kSelf ? pair.other : -1;
      const Eigen::Matrix3Xd Jrel =
          point_jacobian(pair.link, cp.p_WA) - point_jacobian(other, cp.p_WB);
      const int row = static_cast<int>(J.rows());
      J.conservativeResize(row + 1, Eigen::NoChange);
      e.conservativeResize(row + 1);
      J.row(row) = n.transpose() * Jrel;
      e[row] = 0.0;
    }
  }

  // Stage 2 for one contact. Returns false (message set) when it is not established.
  bool approach(const MappedContact& m, ContactApproach& a, std::string& message) {
    const auto& ao = o_.approach;
    const constraints::ContactConstraint& c = *m.c;
    const double target = ao.target_fraction * c.threshold;
    constraints::ConstraintEvaluator::Evaluation ev = evaluate(c);
    double d = ev.contact_distance;
    a.initial_distance = a.final_distance = d;
    core::MotionCheckOptions motion;
    motion.self = p_.collision_options.self;
    motion.world = p_.collision_options.world;
    motion.clearance = ao.clearance;
    std::vector<core::PairRef> blockers;
    const auto establish = [&]() {
      a.blockers = static_cast<int>(blockers.size());
      a.established = true;
      core::update_poses(*p_.collision_model, coll_, state_.q);
      HeldContact h;
      h.link_a = m.link_a;
      h.link_b = m.link_b;
      h.p_La = m.link_a < 0 ? ev.p_WA
                            : Eigen::Vector3d(coll_.kinematics.X_WL[m.link_a].inverse() * ev.p_WA);
      h.p_Lb = m.link_b < 0 ? ev.p_WB
                            : Eigen::Vector3d(coll_.kinematics.X_WL[m.link_b].inverse() * ev.p_WB);
      held_.push_back(h);
      return true;
    };
    if (d >= 0.0 && d <= c.threshold) return establish();
    if (d < 0.0) {
      // Stage 1 separated the collision geometry; the evaluator measures objects on their full
      // mesh, which can still overlap where the convex pieces do not cover it.
      message = c.id() + " penetrates by " + fmt(-d) + " m after penetration removal";
      return false;
    }
    std::string why = "max_steps (" + std::to_string(ao.max_steps) + ") reached";
    Eigen::Vector3d u = sample_direction(m);
    a.directions = 1;
    a.direction_W = u;
    while (a.steps + a.rejected < ao.max_steps) {
      if (d <= c.threshold) return establish();
      if (a.travelled >= ao.max_distance) {
        why = "max_distance (" + fmt(ao.max_distance) + " m) travelled";
        break;
      }
      // Never command more than the gap left above the target: the contact point cannot cross
      // the surface in one step to first order, and the CCD certifies the rest.
      double s = std::min({ao.max_step, d - target, ao.max_distance - a.travelled});
      s = std::max(s, 0.1 * ao.clearance);
      core::update_poses(*p_.collision_model, coll_, state_.q);
      const Eigen::Matrix3Xd Jrel =
          point_jacobian(m.link_a, ev.p_WA) - point_jacobian(m.link_b, ev.p_WB);
      // Rows at the current poses (check_motion below moves coll_'s poses): the approach
      // direction, the held contacts (zero), the blockers (unit separation speed, scaled by s).
      // The relative orientation of the two sides is held (weighted rows): a rotating link
      // brings a different point of it closest, so the commanded point would approach but the
      // distance would not drop.
      Eigen::MatrixXd J0(6, Jrel.cols());
      J0.topRows<3>() = Jrel;
      J0.bottomRows<3>() =
          ao.orientation_weight * (angular_jacobian(m.link_a) - angular_jacobian(m.link_b));
      Eigen::VectorXd unit = Eigen::VectorXd::Zero(6);
      unit.head<3>() = u;
      held_rows(J0, unit);
      const int fixed_rows = static_cast<int>(J0.rows());
      blocker_rows(blockers, J0, unit);
      bool accepted = false, new_blocker = false;
      for (int h = 0; h <= ao.halvings && !accepted; ++h, s *= 0.5) {
        const Eigen::MatrixXd& J = J0;
        Eigen::VectorXd e = s * unit;
        e.segment(3, fixed_rows - 3).setZero();
        const Eigen::VectorXd dq = dls(J, e, ao.damping, ao.max_dof_step);
        Eigen::VectorXd q_new = state_.q + dq;
        enforce_limits(q_new);
        const Eigen::VectorXd q_old = state_.q;
        const core::ContinuousResult ccd = core::check_motion(
            *p_.collision_model, *p_.collision_world, coll_, q_old, q_new, motion);
        if (ccd.status != core::MotionStatus::kFree) {
          // Another pair (e.g. the thumb above the table) blocks the motion: from now on it
          // gets a row moving it away while the contact point approaches; without one the
          // step is only retried shorter.
          if (!is_contact_pair(m, ccd.pair) && add_blocker(blockers, ccd.pair)) {
            new_blocker = true;
            break;
          }
          continue;
        }
        state_.q = q_new;
        const auto ev_new = evaluate(c);
        if (ev_new.contact_distance < 0.0) {  // full mesh overlaps: shorter step
          state_.q = q_old;
          continue;
        }
        // A step that does not bring the pair closer (direction tangential to the surface, arm
        // at its reach or limits) is not retried shorter: the first-order motion is the same.
        if (ev_new.contact_distance > d - 0.1 * s) {
          state_.q = q_old;
          break;
        }
        a.travelled += (Jrel * (q_new - q_old)(movable_)).norm();
        d = ev_new.contact_distance;
        ev = ev_new;
        a.final_distance = d;
        ++a.steps;
        accepted = true;
      }
      if (accepted || new_blocker) continue;
      ++a.rejected;
      if (a.directions >= ao.direction_samples) {
        why = "stalled after " + std::to_string(a.directions) + " force directions";
        break;
      }
      u = sample_direction(m);
      ++a.directions;
      a.direction_W = u;
    }
    a.blockers = static_cast<int>(blockers.size());
    if (d <= c.threshold && d >= 0.0) return establish();
    message = c.id() + " not established: distance " + fmt(d) + " m > threshold " +
              fmt(c.threshold) + " m after travelling " + fmt(a.travelled) + " m in " +
              std::to_string(a.steps) + " steps (" + why + ")";
    return false;
  }

  double check_distance(const ProjectionConstraint& c) {
    return std::visit(
        [&](const auto* k) {
          return p_.evaluator->evaluate(*k, state_, eval_data_, false).distance;
        },
        c);
  }

  ContactProjectionResult run(const std::vector<MappedContact>& contacts,
                              std::vector<std::string> ignored) {
    ContactProjectionResult r;
    r.ignored = std::move(ignored);
    enforce_limits(state_.q);
    r.penetration_removed = remove_penetration(r);
    bool ok = r.penetration_removed;
    if (ok) {
      for (const MappedContact& m : contacts) {
        ContactApproach a;
        a.id = m.c->id();
        std::string message;
        const bool established = approach(m, a, message);
        r.approaches.push_back(a);
        if (!established) {
          r.message = message;
          ok = false;
          break;
        }
      }
    }
    r.q = state_.q;
    r.collision_free = !core::in_collision(*p_.collision_model, *p_.collision_world, coll_,
                                           state_.q, p_.collision_options);
    std::string violated;
    for (const ProjectionConstraint& c : p_.check_constraints) {
      const double dist = check_distance(c);
      r.check_distances.push_back(dist);
      if (!(dist <= o_.tolerance)) {
        violated += (violated.empty() ? "" : ", ") +
                    std::visit([](const auto* k) { return k->id(); }, c) + " (distance " +
                    fmt(dist) + ")";
      }
    }
    if (ok && !r.collision_free) {
      r.message = "the final configuration collides";
      ok = false;
    }
    if (ok && !violated.empty()) {
      r.message = "check constraints violated: " + violated;
      ok = false;
    }
    r.success = ok;
    if (ok) r.message = "all contacts established, all check constraints hold";
    return r;
  }

 private:
  const ContactProjectionProblem& p_;
  const ContactProjectionOptions& o_;
  const core::KinematicModel& robot_;
  constraints::EvaluationData eval_data_;
  core::CollisionData coll_;
  core::Matrix6X J6_;
  std::mt19937_64 rng_;
  std::vector<int> movable_;
  std::vector<int> link_frame_;
  constraints::WorldState state_;
  std::vector<HeldContact> held_;
};

}  // namespace

ContactProjectionResult project_contacts(const ContactProjectionProblem& problem,
                                         const ContactProjectionOptions& options) {
  const std::string where = "ContactProjectionProblem";
  require(problem.evaluator != nullptr, where, "evaluator is null");
  require(problem.collision_model != nullptr, where, "collision_model is null");
  require(problem.collision_world != nullptr, where, "collision_world is null");
  const core::KinematicModel& robot = problem.evaluator->robot();
  require(&problem.collision_model->kinematics() == &robot ||
              problem.collision_model->kinematics().name() == robot.name(),
          where,
          "collision_model describes robot " + problem.collision_model->kinematics().name() +
              ", the evaluator's is " + robot.name());
  require(problem.start.robot == nullptr || problem.start.robot == &robot, where,
          "start.robot is not the evaluator's robot");
  const int n = robot.num_dofs();
  require(problem.start.q.size() == n, where,
          "start.q has " + std::to_string(problem.start.q.size()) + " entries, robot " +
              robot.name() + " has " + std::to_string(n) + " dofs");
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  for (const int dof : problem.dofs) {
    require(dof >= 0 && dof < n, where,
            "dofs: index " + std::to_string(dof) + " outside [0, " + std::to_string(n) + ")");
    require(!seen[static_cast<std::size_t>(dof)], where,
            "dofs: index " + std::to_string(dof) + " listed twice");
    seen[static_cast<std::size_t>(dof)] = true;
  }
  for (const auto& [link, body] : problem.allowed_contacts) {
    require(link >= 0 && link < robot.num_links(), where,
            "allowed_contacts: link index " + std::to_string(link) + " outside the robot");
    require(problem.collision_world->find_body(body).has_value(), where,
            "allowed_contacts: no world body named '" + body + "'");
  }
  require(problem.collision_options.padding == 0.0, where,
          "collision_options.padding must be 0: contacts touch at distances below their "
          "threshold");
  for (const ProjectionConstraint& c : problem.check_constraints) {
    require(!std::visit([](const auto* k) { return k == nullptr; }, c), where,
            "a check constraint is null");
  }
  const auto& pen = options.penetration;
  const auto& ap = options.approach;
  const std::string owhere = "ContactProjectionOptions";
  require(std::isfinite(options.tolerance) && options.tolerance >= 0.0, owhere,
          "tolerance must be finite and >= 0");
  require(pen.max_iterations >= 0 && pen.margin >= 0.0 && pen.damping > 0.0 && pen.max_step > 0.0,
          owhere,
          "penetration: max_iterations >= 0, margin >= 0, damping > 0 and max_step > 0 required");
  require(
      ap.target_fraction > 0.0 && ap.target_fraction < 1.0 && ap.max_step > 0.0 &&
          ap.max_distance > 0.0 && ap.max_steps >= 1 && ap.damping > 0.0 && ap.max_dof_step > 0.0 &&
          ap.direction_samples >= 1 && ap.halvings >= 0 && ap.clearance > 0.0 &&
          ap.avoid_distance > 0.0 && ap.orientation_weight >= 0.0,
      owhere,
      "approach: 0 < target_fraction < 1, max_step, max_distance, damping, max_dof_step, "
      "clearance, avoid_distance > 0, max_steps, direction_samples >= 1, halvings >= 0 required");

  std::vector<MappedContact> contacts;
  std::vector<std::string> ignored;
  for (const constraints::ContactConstraint* c : problem.contacts) {
    require(c != nullptr, where, "a contact constraint is null");
    const std::string cwhere = "constraint " + c->id();
    require(c->threshold > 0.0, cwhere, "threshold must be > 0");
    MappedContact m;
    m.c = c;
    m.link_a = robot_link(*problem.evaluator, c->a, cwhere).value_or(-1);
    m.link_b = robot_link(*problem.evaluator, c->b, cwhere).value_or(-1);
    // The frame the normal region lives in; resolving also rejects unknown objects here.
    const constraints::FrameRef b_frame{constraints::FrameRef::Kind::kContact, c->b, c->a,
                                        Eigen::Isometry3d::Identity(), false};
    m.normal_frame = problem.evaluator->resolve(b_frame);
    problem.evaluator->resolve(constraints::FrameRef{constraints::FrameRef::Kind::kContact, c->a,
                                                     c->b, Eigen::Isometry3d::Identity(), false});
    if (m.link_a < 0 && m.link_b < 0) {
      ignored.push_back(c->id());
      continue;
    }
    contacts.push_back(m);
  }
  Worker worker(problem, options);
  return worker.run(contacts, std::move(ignored));
}

}  // namespace dexpbd::planning
