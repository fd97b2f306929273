// Jerk-limited time parameterisation (issue 6, docs/trajectory_timing.md).
//
// A path of K knots becomes K-1 quintic Hermite segments. Segment k has duration T[k]; knot
// velocities v and accelerations a are functions of the durations that are homogeneous
// (v(cT) = v(T)/c, a(cT) = a(T)/c^2), so the whole trajectory with durations cT is q(t/c):
// peaks of velocity / acceleration / jerk scale by 1/c, 1/c^2, 1/c^3. For one segment the
// factor lambda = max(rv, sqrt(ra), cbrt(rj)) (r = peak / limit, computed exactly from the
// polynomial) is the scale that would make its tightest limit exactly active. Sweeps rescale
// every segment by its own lambda (near time-optimality: every segment ends with an active
// limit); a final global scale by max lambda makes all limits hold by construction.
#include "dexpbd/planning/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "dexpbd/core/error.hpp"

namespace dexpbd::planning {

struct TrajectoryBuilder {
  static Trajectory& start(Trajectory& t, int dofs) {
    t.dofs_ = dofs;
    t.breaks_.clear();
    t.coeffs_.clear();
    t.waypoint_times_.clear();
    t.breaks_.push_back(0.0);
    return t;
  }
  static std::vector<double>& breaks(Trajectory& t) { return t.breaks_; }
  static std::vector<double>& coeffs(Trajectory& t) { return t.coeffs_; }
  static std::vector<double>& waypoint_times(Trajectory& t) { return t.waypoint_times_; }
};

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------
// Polynomial helpers (normalised time s in [0, 1]).

// Real roots of a2 s^2 + a1 s + a0 in the open interval (0, 1), ascending; returns the count.
int quadratic_roots_01(double a2, double a1, double a0, double* roots) {
  int n = 0;
  const double scale = std::abs(a2) + std::abs(a1) + std::abs(a0);
  if (scale == 0.0) return 0;
  if (std::abs(a2) <= 1e-14 * scale) {
    if (std::abs(a1) <= 1e-14 * scale) return 0;
    const double r = -a0 / a1;
    if (r > 0.0 && r < 1.0) roots[n++] = r;
    return n;
  }
  const double disc = a1 * a1 - 4.0 * a2 * a0;
  if (disc < 0.0) return 0;
  const double sq = std::sqrt(disc);
  const double qq = -0.5 * (a1 + (a1 >= 0.0 ? sq : -sq));
  double r1 = qq / a2;
  double r2 = qq != 0.0 ? a0 / qq : r1;
  if (r1 > r2) std::swap(r1, r2);
  if (r1 > 0.0 && r1 < 1.0) roots[n++] = r1;
  if (r2 > 0.0 && r2 < 1.0 && r2 != r1) roots[n++] = r2;
  return n;
}

// Peaks of |P'|, |P''|, |P'''| on s in [0, 1] for P(s) = sum_k C[k] s^k, k = 0..5 (only C1..C5
// matter). Exact up to round-off: the extrema are searched at the interval ends and at the roots
// of the next derivative (quadratic in closed form, cubic by safeguarded Newton on its monotone
// pieces).
struct Peaks {
  double v, a, j;
};

// P'(s)  = c1 + 2c2 s + 3c3 s^2 + 4c4 s^3 + 5c5 s^4
// P''(s) = 2c2 + 6c3 s + 12c4 s^2 + 20c5 s^3
// P'''(s)= 6c3 + 24c4 s + 60c5 s^2
template <class V>
struct QuinticT {
  V c1, c2, c3, c4, c5;
  V vel(double s) const { return c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5))); }
  V acc(double s) const { return 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5)); }
  template <class S>
  V jrk(S s) const {
    return 6 * c3 + s * (24 * c4 + s * 60 * c5);
  }
};
using Quintic = QuinticT<double>;

// Two dofs at once (GCC/Clang vector extension; element-wise IEEE operations, so the results
// are bit-identical to the scalar code).
typedef double Double2 __attribute__((vector_size(16)));
typedef long long Mask2 __attribute__((vector_size(16)));

// std::abs / std::max / selects for both types (max(a, b) = a < b ? b : a, as std::max).
inline double abs_of(double x) { return std::abs(x); }
inline Double2 abs_of(Double2 x) {
  const Mask2 m = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  return reinterpret_cast<Double2>(reinterpret_cast<Mask2>(x) & m);
}
inline double max_of(double a, double b) { return std::max(a, b); }
inline Double2 max_of(Double2 a, Double2 b) { return a < b ? b : a; }
inline double in_01(double s, double x) { return (s > 0.0) & (s < 1.0) ? x : 0.0; }
inline Double2 in_01(Double2 s, Double2 x) {
  const Double2 zero = {0.0, 0.0};
  return (s > 0.0) & (s < 1.0) ? x : zero;
}
inline double above(double x, double y, double value) { return x > y ? value : 0.0; }
inline Double2 above(Double2 x, Double2 y, Double2 value) {
  const Double2 zero = {0.0, 0.0};
  return x > y ? value : zero;
}

// Cheap part of the peaks: the exact |jerk| peak (a quadratic, extremum at its vertex), the
// end-point values of |P'| and |P''| (exact lower bounds of their peaks) and upper bounds of
// those peaks from the Bernstein coefficients (convex hull property). Branch-free.
template <class V>
struct PeakBoundsT {
  V j;            // exact jerk peak
  V v_end, v_up;  // the velocity peak is in [v_end, v_up]
  V a_end, a_up;  // the acceleration peak is in [a_end, a_up]
};

template <class V>
inline PeakBoundsT<V> peak_bounds(const QuinticT<V>& p) {
  PeakBoundsT<V> b;
  const V s = -p.c4 / (5.0 * p.c5);  // jerk vertex (NaN or +-inf when c5 == 0)
  const V jv = in_01(s, abs_of(p.jrk(s)));
  b.j = max_of(max_of(abs_of(p.jrk(0.0)), abs_of(p.jrk(1.0))), jv);
  b.v_end = max_of(abs_of(p.c1), abs_of(p.vel(1.0)));
  {
    const V e0 = p.c1, e1 = 2 * p.c2, e2 = 3 * p.c3, e3 = 4 * p.c4;
    const V b1 = e0 + 0.25 * e1, b2 = e0 + 0.5 * e1 + e2 / 6.0,
            b3 = e0 + 0.75 * e1 + 0.5 * e2 + 0.25 * e3;
    b.v_up = max_of(max_of(b.v_end, abs_of(b1)), max_of(abs_of(b2), abs_of(b3)));
  }
  b.a_end = max_of(abs_of(p.acc(0.0)), abs_of(p.acc(1.0)));
  {
    const V e0 = 2 * p.c2, e1 = 6 * p.c3, e2 = 12 * p.c4;
    b.a_up = max_of(b.a_end, max_of(abs_of(e0 + e1 / 3.0), abs_of(e0 + 2.0 * e1 / 3.0 + e2 / 3.0)));
  }
  return b;
}

// Normalised quintic Hermite coefficients c3, c4, c5 (s in [0, 1]) for displacement D, scaled
// boundary velocities V = v T and accelerations A = a T^2.
template <class V>
inline void hermite5(V D, V V0, V V1, V A0, V A1, V& c3, V& c4, V& c5) {
  c3 = 10 * D - 6 * V0 - 4 * V1 - 1.5 * A0 + 0.5 * A1;
  c4 = -15 * D + 8 * V0 + 7 * V1 + 1.5 * A0 - A1;
  c5 = 6 * D - 3 * V0 - 3 * V1 - 0.5 * A0 + 0.5 * A1;
}

// Exact |P''| peak (a cubic: its values at the ends and at the roots of the jerk) and, when
// `with_velocity`, the exact |P'| peak (the quartic at the roots of the acceleration, found by
// safeguarded Newton on the monotone pieces of the cubic). `a` / `v` enter as the end-point
// values and leave as the peaks.
inline void interior_peaks(const Quintic& p, bool with_velocity, double& a, double& v) {
  const double a0 = p.acc(0.0), a1 = p.acc(1.0);
  double jr[2];
  const int nj = quadratic_roots_01(60 * p.c5, 24 * p.c4, 6 * p.c3, jr);
  double knots[4];
  double avals[4];
  int nk = 0;
  knots[nk] = 0.0;
  avals[nk++] = a0;
  for (int i = 0; i < nj; ++i) {
    knots[nk] = jr[i];
    avals[nk] = p.acc(jr[i]);
    a = std::max(a, std::abs(avals[nk]));
    ++nk;
  }
  knots[nk] = 1.0;
  avals[nk++] = a1;
  if (!with_velocity) return;
  for (int i = 0; i + 1 < nk; ++i) {
    double lo = knots[i], hi = knots[i + 1];
    const double flo = avals[i], fhi = avals[i + 1];
    if (flo == 0.0) {
      v = std::max(v, std::abs(p.vel(lo)));
      continue;
    }
    if ((flo > 0.0) == (fhi > 0.0)) continue;
    if (fhi == 0.0) {
      v = std::max(v, std::abs(p.vel(hi)));
      continue;
    }
    // Safeguarded Newton (bisection when Newton leaves the bracket).
    double s = 0.5 * (lo + hi);
    for (int it = 0; it < 40; ++it) {
      const double f = p.acc(s);
      if (f == 0.0) break;
      if ((f > 0.0) == (flo > 0.0)) {
        lo = s;
      } else {
        hi = s;
      }
      const double df = p.jrk(s);
      double next = df != 0.0 ? s - f / df : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - s) <= 1e-10) {
        s = next;
        break;
      }
      s = next;
    }
    v = std::max(v, std::abs(p.vel(s)));
  }
}

// All three peaks exactly (check_trajectory_analytic).
inline Peaks poly_peaks(double c1, double c2, double c3, double c4, double c5) {
  const Quintic p{c1, c2, c3, c4, c5};
  const PeakBoundsT<double> b = peak_bounds(p);
  Peaks out{b.v_end, b.a_end, b.j};
  const bool need_v = b.v_up > b.v_end;
  if (need_v || b.a_up > b.a_end) interior_peaks(p, need_v, out.a, out.v);
  return out;
}

// ---------------------------------------------------------------------------------------
// Validation.

std::string where_name(const char* fn) { return std::string(fn); }

void validate_limits(const char* fn, const TimingLimits& limits) {
  const auto n = limits.velocity.size();
  if (n == 0) throw InputError(where_name(fn), "limits: no dofs (velocity limits empty)");
  if (limits.acceleration.size() != n || limits.jerk.size() != n) {
    std::ostringstream os;
    os << "limits: velocity has " << n << " entries, acceleration " << limits.acceleration.size()
       << ", jerk " << limits.jerk.size() << " (must be equal)";
    throw InputError(where_name(fn), os.str());
  }
  const auto check = [&](const Eigen::VectorXd& v, const char* what) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!std::isfinite(v[j]) || !(v[j] > 0.0)) {
        std::ostringstream os;
        os << "limits: " << what << " limit of dof " << j << " is " << v[j]
           << " (must be finite and > 0)";
        throw InputError(where_name(fn), os.str());
      }
    }
  };
  check(limits.velocity, "velocity");
  check(limits.acceleration, "acceleration");
  check(limits.jerk, "jerk");
}

void validate_waypoints(const char* fn, const std::vector<Eigen::VectorXd>& waypoints,
                        Eigen::Index dofs, std::size_t min_count) {
  if (waypoints.size() < min_count) {
    std::ostringstream os;
    os << "need at least " << min_count << " waypoint" << (min_count > 1 ? "s" : "") << ", got "
       << waypoints.size();
    throw InputError(where_name(fn), os.str());
  }
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (waypoints[i].size() != dofs) {
      std::ostringstream os;
      os << "waypoint " << i << " has " << waypoints[i].size() << " entries, expected " << dofs;
      throw InputError(where_name(fn), os.str());
    }
    for (Eigen::Index j = 0; j < dofs; ++j) {
      if (!std::isfinite(waypoints[i][j])) {
        std::ostringstream os;
        os << "waypoint " << i << ", dof " << j << " is " << waypoints[i][j] << " (must be finite)";
        throw InputError(where_name(fn), os.str());
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// The spline solver.

class SplineSolver {
 public:
  SplineSolver(const TimingLimits& limits, const TimingOptions& options)
      : d_(static_cast<int>(limits.velocity.size())), options_(options) {
    inv_v_.resize(d_);
    inv_a_.resize(d_);
    inv_j_.resize(d_);
    for (int j = 0; j < d_; ++j) {
      inv_v_[j] = 1.0 / limits.velocity[j];
      inv_a_[j] = 1.0 / limits.acceleration[j];
      inv_j_[j] = 1.0 / limits.jerk[j];
    }
    scratch_.resize(static_cast<std::size_t>(5) * d_);
  }

  // Knots (row-major: knot, dof). `start_v` / `start_a` non-null: fixed start state.
  void set_knots(std::vector<double> q, int knots, const double* start_v, const double* start_a) {
    q_ = std::move(q);
    n_ = knots;
    fixed_start_ = start_v != nullptr && start_a != nullptr;
    v0_.assign(d_, 0.0);
    a0_.assign(d_, 0.0);
    if (start_v != nullptr && start_a != nullptr) {
      for (int j = 0; j < d_; ++j) {
        v0_[j] = start_v[j];
        a0_[j] = start_a[j];
      }
    }
    v_.assign(static_cast<std::size_t>(n_) * d_, 0.0);
    a_.assign(static_cast<std::size_t>(n_) * d_, 0.0);
    T_.assign(std::max(0, n_ - 1), 0.0);
    seg_.resize(static_cast<std::size_t>(std::max(0, n_ - 1)));
  }

  // Optimises the durations. Returns the worst lambda of the result (<= 1: feasible); with a
  // rest start it is only evaluated when `report_worst` (it is <= 1 by construction there).
  double solve(bool report_worst = true) {
    if (n_ < 2) return 0.0;
    if (fixed_start_) {
      // Reference: the same knots timed from rest (always feasible); the fixed-start
      // optimisation searches durations in a box around it.
      std::vector<double> v0 = v0_, a0 = a0_;
      std::fill(v0_.begin(), v0_.end(), 0.0);
      std::fill(a0_.begin(), a0_.end(), 0.0);
      fixed_start_ = false;
      solve(false);
      fixed_start_ = true;
      v0_ = v0;
      a0_ = a0;
      for (int j = 0; j < d_; ++j) {
        T_[0] = std::max({T_[0], std::abs(v0_[j]) * inv_a_[j], std::abs(a0_[j]) * inv_j_[j]});
      }
      ref_T_ = T_;
    } else {
      init_durations();
    }
    const int segs = n_ - 1;
    lambda_.assign(segs, 0.0);
    const double margin = 1.0 + std::max(0.0, options_.limit_margin);
    // Sweeps: T_k <- T_k lambda_k^gamma. With a rest start, durations x max lambda are
    // feasible (homogeneity), so each sweep yields a feasible candidate of total duration
    // max(lambda) sum(T); a sweep that does not improve the best candidate is undone and
    // retried with half the step (gamma), so the result never gets worse than the start.
    double gamma = 1.0;
    double best_total = kInf, best_feasible_total = kInf;
    bool have_best = false;
    best_T_.assign(T_.begin(), T_.end());
    best_lambda_.assign(segs, 1.0);
    int first = 0;  // segment evaluated first: the tightest one of the previous sweep
    for (int it = 0; it < options_.max_iterations; ++it) {
      knot_states();
      double dev = 0.0, c = 0.0, total = 0.0;
      for (int k = 0; k < segs; ++k) total += T_[k];
      // A sweep is undone when c * total >= best_total, and c, dev only grow with every
      // segment evaluated: once that is certain (and the sweep can neither stop the loop on
      // `tolerance` nor be the best feasible fixed-start candidate) the remaining segments
      // cannot change the outcome and are not evaluated.
      bool undone = false;
      int tightest = first;
      for (int i = 0; i < segs; ++i) {
        const int k = i == 0 ? first : (i <= first ? i - 1 : i);
        lambda_[k] = segment_lambda(k);
        dev = std::max(dev, std::abs(lambda_[k] - 1.0));
        if (lambda_[k] > c) tightest = k;
        c = std::max(c, lambda_[k]);
        if (!(c * total < best_total) && dev >= options_.tolerance &&
            (!fixed_start_ || c > 1.0 || total >= best_feasible_total)) {
          undone = true;
          break;
        }
      }
      if (!undone && fixed_start_ && c <= 1.0 && total < best_feasible_total) {
        best_feasible_total = total;
        best_feasible_T_ = T_;
      }
      if (!undone && c * total < best_total) {
        best_total = c * total;
        best_T_ = T_;
        best_lambda_ = lambda_;
        have_best = true;
        first = tightest;
        gamma = std::min(1.0, 1.5 * gamma);
      } else {
        T_ = best_T_;
        lambda_ = best_lambda_;
        gamma *= 0.5;
        if (gamma < 1.0 / 64) break;
      }
      if (dev < options_.tolerance) break;
      for (int k = 0; k < segs; ++k) {
        if (k == 0 && fixed_start_) continue;
        const double l = std::clamp(lambda_[k], 0.25, 4.0);
        T_[k] *= gamma == 1.0 ? l : std::pow(l, gamma);
        if (fixed_start_) T_[k] = std::clamp(T_[k], 0.5 * ref_T_[k], 4.0 * ref_T_[k]);
      }
      if (fixed_start_) search_first(false);
    }
    if (!fixed_start_) {
      // Global scale of the best candidate: exact by homogeneity. Its lambdas are those of the
      // sweep that produced it (the same durations give the same knot states).
      T_ = best_T_;
      double c = 0.0;
      if (have_best) {
        for (int k = 0; k < segs; ++k) c = std::max(c, best_lambda_[k]);
      } else {
        knot_states();
        for (int k = 0; k < segs; ++k) c = std::max(c, segment_lambda(k));
      }
      c *= margin;
      for (double& t : T_) t *= c;
      knot_states();
      double worst = 0.0;
      if (report_worst) {
        for (int k = 0; k < segs; ++k) worst = std::max(worst, segment_lambda(k));
      }
      return worst;
    }
    // Fixed start state: not homogeneous in the first duration. Take the shortest feasible
    // sweep, else repair the best one by local stretching.
    if (best_feasible_total < kInf) {
      T_ = best_feasible_T_;
    } else {
      T_ = best_T_;
    }
    double worst = kInf;
    bool repaired = false;
    for (int round = 0; round < 60; ++round) {
      knot_states();
      worst = 0.0;
      double c = 0.0;
      for (int k = 0; k < segs; ++k) {
        lambda_[k] = segment_lambda(k);
        worst = std::max(worst, lambda_[k]);
        if (k > 0) c = std::max(c, lambda_[k]);
      }
      if (worst <= 1.0) {
        repaired = true;
        break;
      }
      // Segments after the first: one common stretch (they are homogeneous among themselves
      // up to the influence of the start state); the first: a search over its duration.
      if (c > 1.0) {
        for (int k = 1; k < segs; ++k) T_[k] *= std::min(c * margin, 2.0);
      }
      if (lambda_[0] > 1.0) search_first(true);
    }
    if (!repaired) {
      // Out of rounds: the knot states and the reported ratio must match the final durations.
      knot_states();
      worst = 0.0;
      for (int k = 0; k < segs; ++k) worst = std::max(worst, segment_lambda(k));
    }
    return worst;
  }

  int knots() const { return n_; }
  double total() const {
    double t = 0.0;
    for (double x : T_) t += x;
    return t;
  }
  const std::vector<double>& durations() const { return T_; }

  // Appends the segments as pieces to `traj` starting at time `t0`; records the knot times
  // (knots 1..n-1) in `knot_times`.
  void emit(Trajectory& traj, double t0, std::vector<double>& knot_times) const {
    auto& breaks = TrajectoryBuilder::breaks(traj);
    auto& coeffs = TrajectoryBuilder::coeffs(traj);
    double t = t0;
    for (int k = 0; k < n_ - 1; ++k) {
      const double T = T_[k];
      const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
      for (int j = 0; j < d_; ++j) {
        const std::size_t i0 = static_cast<std::size_t>(k) * d_ + j, i1 = i0 + d_;
        const double D = q_[i1] - q_[i0];
        double c3, c4, c5;
        hermite5(D, v_[i0] * T, v_[i1] * T, a_[i0] * T2, a_[i1] * T2, c3, c4, c5);
        coeffs.push_back(q_[i0]);
        coeffs.push_back(v_[i0]);
        coeffs.push_back(0.5 * a_[i0]);
        coeffs.push_back(c3 / T3);
        coeffs.push_back(c4 / T4);
        coeffs.push_back(c5 / T5);
      }
      t += T;
      breaks.push_back(t);
      knot_times.push_back(t);
    }
  }

 private:
  double knot_velocity(int k, int j) const {
    if (k == 0) return v0_[j];
    if (k == n_ - 1) return 0.0;
    const std::size_t i = static_cast<std::size_t>(k) * d_ + j;
    const double h1 = T_[k - 1], h2 = T_[k];
    const double s1 = (q_[i] - q_[i - d_]) / h1, s2 = (q_[i + d_] - q_[i]) / h2;
    if (!(s1 * s2 > 0.0)) return 0.0;
    // Shape-preserving (PCHIP, Fritsch-Butland) weighted harmonic mean of the two slopes.
    const double w1 = 2 * h2 + h1, w2 = h2 + 2 * h1;
    return (w1 + w2) / (w1 / s1 + w2 / s2);
  }

  void knot_states() {
    if (options_.knot_rule == KnotRule::kMinimumJerk) {
      min_jerk_states();
      return;
    }
    for (int k = 0; k < n_; ++k) {
      for (int j = 0; j < d_; ++j) v_[static_cast<std::size_t>(k) * d_ + j] = knot_velocity(k, j);
    }
    for (int k = 0; k < n_; ++k) knot_acceleration(k);
  }

  void knot_acceleration(int k) {
    double* a = &a_[static_cast<std::size_t>(k) * d_];
    if (k == 0) {
      std::copy(a0_.begin(), a0_.end(), a);
      return;
    }
    if (k == n_ - 1 || options_.knot_rule == KnotRule::kShapePreservingZeroAcceleration) {
      std::fill(a, a + d_, 0.0);
      return;
    }
    const double* vp = &v_[static_cast<std::size_t>(k - 1) * d_];
    const double* vn = &v_[static_cast<std::size_t>(k + 1) * d_];
    const double inv = 1.0 / (T_[k - 1] + T_[k]);
    for (int j = 0; j < d_; ++j) a[j] = (vn[j] - vp[j]) * inv;
  }

  // Knot velocities and accelerations minimising sum_k int jerk^2 dt for the current
  // durations: per dof a block-tridiagonal SPD system in (v_k, a_k) of the interior knots; the
  // matrix depends on the durations only, so it is factorised once for all dofs.
  // Per segment: M = T^-5 S H S, S = diag(1, T, T^2, T, T^2), z = (D, v_k, a_k, v_k1, a_k1).
  void segment_gram(int k) {
    const double* H = jerk_gram();
    const double T = T_[k];
    const double sc[5] = {1.0, T, T * T, T, T * T};
    const double inv5 = 1.0 / (T * T * T * T * T);
    double* M = seg_[k].m;
    for (int r = 0; r < 5; ++r) {
      for (int c = 0; c < 5; ++c) M[r * 5 + c] = H[r * 5 + c] * sc[r] * sc[c] * inv5;
    }
  }

  void min_jerk_states() {
    const int m = n_ - 2;
    for (int j = 0; j < d_; ++j) {
      v_[j] = v0_[j];
      a_[j] = a0_[j];
      v_[static_cast<std::size_t>(n_ - 1) * d_ + j] = 0.0;
      a_[static_cast<std::size_t>(n_ - 1) * d_ + j] = 0.0;
    }
    if (m <= 0) return;
    for (int k = 0; k < n_ - 1; ++k) segment_gram(k);
    // Block Thomas factorisation: W_i = Diag_i - Off_{i-1}^T G_{i-1}, G_i = W_i^-1 Off_i.
    fac_.resize(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) {
      const int k = i + 1;              // knot
      const double* L = seg_[k - 1].m;  // segment ending at knot k: rows/cols 3,4
      const double* R = seg_[k].m;      // segment starting at knot k: rows/cols 1,2
      double w00 = L[3 * 5 + 3] + R[1 * 5 + 1], w01 = L[3 * 5 + 4] + R[1 * 5 + 2];
      double w10 = L[4 * 5 + 3] + R[2 * 5 + 1], w11 = L[4 * 5 + 4] + R[2 * 5 + 2];
      if (i > 0) {
        // Off_{i-1} = M_{k-1}[1:3, 3:5]; subtract Off^T G_{i-1}.
        const double o00 = L[1 * 5 + 3], o01 = L[1 * 5 + 4], o10 = L[2 * 5 + 3], o11 = L[2 * 5 + 4];
        const double* G = fac_[i - 1].g;
        w00 -= o00 * G[0] + o10 * G[2];
        w01 -= o00 * G[1] + o10 * G[3];
        w10 -= o01 * G[0] + o11 * G[2];
        w11 -= o01 * G[1] + o11 * G[3];
      }
      const double det = w00 * w11 - w01 * w10;
      double* Wi = fac_[i].winv;
      Wi[0] = w11 / det;
      Wi[1] = -w01 / det;
      Wi[2] = -w10 / det;
      Wi[3] = w00 / det;
      double* G = fac_[i].g;
      if (i + 1 < m) {
        const double o00 = R[1 * 5 + 3], o01 = R[1 * 5 + 4], o10 = R[2 * 5 + 3], o11 = R[2 * 5 + 4];
        G[0] = Wi[0] * o00 + Wi[1] * o10;
        G[1] = Wi[0] * o01 + Wi[1] * o11;
        G[2] = Wi[2] * o00 + Wi[3] * o10;
        G[3] = Wi[2] * o01 + Wi[3] * o11;
      } else {
        G[0] = G[1] = G[2] = G[3] = 0.0;
      }
    }
    // Forward substitution for every dof (y stored in v_/a_ of the interior knots).
    for (int i = 0; i < m; ++i) {
      const int k = i + 1;
      const std::size_t base = static_cast<std::size_t>(k) * d_;
      forward_row(d_, seg_[k - 1].m, seg_[k].m, fac_[i].winv, i == 0, &q_[base], &v_[base],
                  &a_[base]);
    }
    // Back substitution: x_i = y_i - G_i x_{i+1}.
    for (int i = m - 2; i >= 0; --i) {
      const std::size_t base = static_cast<std::size_t>(i + 1) * d_;
      backward_row(d_, fac_[i].g, &v_[base], &a_[base]);
    }
  }

  // One knot row of the forward substitution: q, v, a point at the knot's row (previous and
  // next rows d away); `first`: the previous knot is the known start state.
  static void forward_row(int d, const double* L, const double* R, const double* Wi, bool first,
                          const double* __restrict q, double* __restrict v, double* __restrict a) {
    const double l30 = L[3 * 5 + 0], l40 = L[4 * 5 + 0], r10 = R[1 * 5 + 0], r20 = R[2 * 5 + 0];
    // Coefficients of the previous knot's (v, a): the start knot's own terms, or Off^T.
    const double p0v = first ? L[3 * 5 + 1] : L[1 * 5 + 3],
                 p0a = first ? L[3 * 5 + 2] : L[2 * 5 + 3];
    const double p1v = first ? L[4 * 5 + 1] : L[1 * 5 + 4],
                 p1a = first ? L[4 * 5 + 2] : L[2 * 5 + 4];
    const double w0 = Wi[0], w1 = Wi[1], w2 = Wi[2], w3 = Wi[3];
    for (int j = 0; j < d; ++j) {
      const double Dl = q[j] - q[j - d], Dr = q[j + d] - q[j];
      double r0 = -(l30 * Dl + r10 * Dr);
      double r1 = -(l40 * Dl + r20 * Dr);
      const double yv = v[j - d], ya = a[j - d];
      r0 -= p0v * yv + p0a * ya;
      r1 -= p1v * yv + p1a * ya;
      v[j] = w0 * r0 + w1 * r1;
      a[j] = w2 * r0 + w3 * r1;
    }
  }

  // One knot row of the back substitution (v, a at the knot's row, the next row d away).
  static void backward_row(int d, const double* G, double* __restrict v, double* __restrict a) {
    const double g0 = G[0], g1 = G[1], g2 = G[2], g3 = G[3];
    for (int j = 0; j < d; ++j) {
      const double xv = v[j + d], xa = a[j + d];
      v[j] -= g0 * xv + g1 * xa;
      a[j] -= g2 * xv + g3 * xa;
    }
  }

  // Gram matrix of the normalised jerk of a quintic Hermite segment in z = (D, V0, A0, V1, A1):
  // int_0^1 P'''(s)^2 ds = z^T H z (3-point Gauss-Legendre, exact for the quartic integrand).
  static const double* jerk_gram() {
    static const auto H = [] {
      std::array<double, 25> h{};
      const double r = 0.5 * std::sqrt(0.6);
      const double nodes[3] = {0.5 - r, 0.5, 0.5 + r}, weights[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
      for (int qn = 0; qn < 3; ++qn) {
        const double s = nodes[qn];
        const double w3 = 6.0, w4 = 24.0 * s, w5 = 60.0 * s * s;
        const double g[5] = {10 * w3 - 15 * w4 + 6 * w5, -6 * w3 + 8 * w4 - 3 * w5,
                             -1.5 * w3 + 1.5 * w4 - 0.5 * w5, -4 * w3 + 7 * w4 - 3 * w5,
                             0.5 * w3 - w4 + 0.5 * w5};
        for (int a = 0; a < 5; ++a) {
          for (int b = 0; b < 5; ++b) h[a * 5 + b] += weights[qn] * g[a] * g[b];
        }
      }
      return h;
    }();
    return H.data();
  }

  struct SegmentGram {
    double m[25];
  };
  struct BlockFactor {
    double winv[4];
    double g[4];
  };
  std::vector<SegmentGram> seg_;
  std::vector<BlockFactor> fac_;
  std::vector<double> scratch_;               // 5 x d: per-dof bounds of segment_lambda
  double first_s_[4] = {0.0, 0.0, 0.0, 0.0};  // knot-1 system of the first-duration search
  std::vector<double> first_zv_, first_za_, first_tv_, first_ta_;

  // Scale factor that makes the tightest limit of segment k exactly active:
  // max(rv, sqrt(ra), cbrt(rj)) / T over all dofs, with the exact peaks. Two passes: the cheap
  // bounds of every dof first (exact jerk peaks, end-point values, Bernstein upper bounds; a
  // branch-free loop), then the exact interior extrema only for the dofs whose upper bound could
  // still raise the result (a peak below the value already reached cannot change the maximum,
  // so the result is the same as with every peak evaluated exactly).
  double segment_lambda(int k) {
    const double T = T_[k];
    const double T2 = T * T;
    const std::size_t base = static_cast<std::size_t>(k) * d_;
    segment_bounds(d_, T, &q_[base], &v_[base], &a_[base], inv_v_.data(), inv_a_.data(),
                   inv_j_.data(), scratch_.data());
    const double* rv_end = scratch_.data();
    const double* ra_end = rv_end + d_;
    const double* rj_all = ra_end + d_;
    const double* v_up = rj_all + d_;
    const double* a_up = v_up + d_;
    double rv = 0.0, ra = 0.0, rj = 0.0;
    for (int j = 0; j < d_; ++j) {
      rv = std::max(rv, rv_end[j]);
      ra = std::max(ra, ra_end[j]);
      rj = std::max(rj, rj_all[j]);
    }
    const double cbrt_rj = std::cbrt(rj);  // rj is exact after the first pass
    double reached = std::max({rv, std::sqrt(ra), cbrt_rj});
    for (int j = 0; j < d_; ++j) {
      // A velocity peak counts when its bound exceeds the result so far; an acceleration peak
      // when the square root of its bound does.
      const bool need_v = v_up[j] > rv && v_up[j] > reached;
      const bool need_a = need_v || (a_up[j] > ra && std::sqrt(a_up[j]) > reached);
      if (!need_a) continue;
      const std::size_t i0 = base + j, i1 = i0 + d_;
      const double V0 = v_[i0] * T, A0 = a_[i0] * T2;
      double c3, c4, c5;
      hermite5(q_[i1] - q_[i0], V0, v_[i1] * T, A0, a_[i1] * T2, c3, c4, c5);
      const Quintic p{V0, 0.5 * A0, c3, c4, c5};
      double pa = std::max(std::abs(p.acc(0.0)), std::abs(p.acc(1.0)));
      double pv = std::max(std::abs(p.c1), std::abs(p.vel(1.0)));
      interior_peaks(p, need_v, pa, pv);
      const double nv = pv * inv_v_[j], na = pa * inv_a_[j];
      if (nv > rv || na > ra) {
        rv = std::max(rv, nv);
        ra = std::max(ra, na);
        reached = std::max({rv, std::sqrt(ra), cbrt_rj});
      }
    }
    return reached / T;
  }

  // First pass of segment_lambda for one segment (knot rows q/v/a at its start, the next rows
  // d further): per dof the ratios (peak / limit) rv_end, ra_end (end points), rj (exact) and the
  // upper bounds v_up, a_up (0 where the end value is already the peak), stored in `out` as five
  // rows of d.
  static void segment_bounds(int d, double T, const double* __restrict q,
                             const double* __restrict v, const double* __restrict a,
                             const double* __restrict inv_v, const double* __restrict inv_a,
                             const double* __restrict inv_j, double* __restrict out) {
    const double T2 = T * T;
    double* __restrict rv_end = out;
    double* __restrict ra_end = out + d;
    double* __restrict rj = out + 2 * d;
    double* __restrict v_up = out + 3 * d;
    double* __restrict a_up = out + 4 * d;
    const auto one = [&](auto qa, auto qb, auto va, auto vb, auto aa, auto ab, auto iv, auto ia,
                         auto ij, auto* o_rv, auto* o_ra, auto* o_rj, auto* o_vu, auto* o_au) {
      const auto V0 = va * T, A0 = aa * T2;
      decltype(V0 + 0.0) c3, c4, c5;
      hermite5<decltype(V0 + 0.0)>(qb - qa, V0, vb * T, A0, ab * T2, c3, c4, c5);
      const auto b = peak_bounds(QuinticT<decltype(V0 + 0.0)>{V0, 0.5 * A0, c3, c4, c5});
      *o_rv = b.v_end * iv;
      *o_ra = b.a_end * ia;
      *o_rj = b.j * ij;
      *o_vu = above(b.v_up, b.v_end, b.v_up * iv);
      *o_au = above(b.a_up, b.a_end, b.a_up * ia);
    };
    const auto ld = [](const double* p) {
      Double2 x;
      std::memcpy(&x, p, sizeof x);
      return x;
    };
    int j = 0;
    for (; j + 2 <= d; j += 2) {
      Double2 o[5];
      one(ld(q + j), ld(q + d + j), ld(v + j), ld(v + d + j), ld(a + j), ld(a + d + j),
          ld(inv_v + j), ld(inv_a + j), ld(inv_j + j), &o[0], &o[1], &o[2], &o[3], &o[4]);
      std::memcpy(rv_end + j, &o[0], sizeof o[0]);
      std::memcpy(ra_end + j, &o[1], sizeof o[1]);
      std::memcpy(rj + j, &o[2], sizeof o[2]);
      std::memcpy(v_up + j, &o[3], sizeof o[3]);
      std::memcpy(a_up + j, &o[4], sizeof o[4]);
    }
    for (; j < d; ++j) {
      one(q[j], q[d + j], v[j], v[d + j], a[j], a[d + j], inv_v[j], inv_a[j], inv_j[j], rv_end + j,
          ra_end + j, rj + j, v_up + j, a_up + j);
    }
  }

  void init_durations() {
    double* cube = scratch_.data();  // per dof D / jerk limit
    for (int k = 0; k < n_ - 1; ++k) {
      // T = max over dofs of D/v, sqrt(D/a), cbrt(D/j). sqrt is correctly rounded, hence
      // monotone: one sqrt of the largest D/a gives its maximum. cbrt (< 1 ulp error) is only
      // evaluated for the dofs within 1e-14 of the largest D/j: the others are provably below.
      double T = 0.0, xa = 0.0, xj = 0.0;
      for (int j = 0; j < d_; ++j) {
        const std::size_t i0 = static_cast<std::size_t>(k) * d_ + j;
        const double D = std::abs(q_[i0 + d_] - q_[i0]);
        T = std::max(T, D * inv_v_[j]);
        xa = std::max(xa, D * inv_a_[j]);
        cube[j] = D * inv_j_[j];
        xj = std::max(xj, cube[j]);
      }
      T = std::max(T, std::sqrt(xa));
      const double near = xj * (1.0 - 1e-14);
      for (int j = 0; j < d_; ++j) {
        if (cube[j] >= near) T = std::max(T, std::cbrt(cube[j]));
      }
      if (k == 0 && fixed_start_) {
        for (int j = 0; j < d_; ++j) {
          T = std::max({T, std::abs(v0_[j]) * inv_a_[j], std::sqrt(std::abs(v0_[j]) * inv_j_[j]),
                        std::abs(a0_[j]) * inv_j_[j]});
        }
      }
      T_[k] = T > 0.0 ? T : 1e-3;
    }
  }

  // Lambda of the first segment for a trial duration (neighbouring knot states updated).
  double first_lambda(double T0) {
    T_[0] = T0;
    if (options_.knot_rule == KnotRule::kMinimumJerk) {
      first_min_jerk_states();
      return segment_lambda(0);
    }
    const int upto = std::min(n_ - 1, 2);
    for (int k = 1; k <= upto; ++k) {
      for (int j = 0; j < d_; ++j) v_[static_cast<std::size_t>(k) * d_ + j] = knot_velocity(k, j);
    }
    knot_acceleration(1);
    return segment_lambda(0);
  }

  // The search over the first duration needs only the minimum-jerk state at knot 1. The
  // interior knots 2..n-2 are eliminated once per search (backwards, their durations stay
  // fixed), leaving per dof a 2x2 system at knot 1 whose only T_0-dependent part is segment 0:
  // (S + M0[3:5, 3:5]) x_1 = z - M0[3:5, 0:3] (D_0, v_0, a_0).
  void prepare_first_search() {
    const int m = n_ - 2;
    if (m <= 0) return;
    for (int k = 1; k < n_ - 1; ++k) segment_gram(k);
    const auto D = [&](int k, int j) {
      const std::size_t i = static_cast<std::size_t>(k) * d_ + j;
      return q_[i + d_] - q_[i];
    };
    // Knot kk's own block and right-hand side without its left segment (kk == 1) or with it.
    const auto own = [&](int kk, bool with_left, double* U, double* zv, double* za) {
      const double* R = seg_[kk].m;
      U[0] = R[1 * 5 + 1];
      U[1] = R[1 * 5 + 2];
      U[2] = R[2 * 5 + 1];
      U[3] = R[2 * 5 + 2];
      const double* L = with_left ? seg_[kk - 1].m : nullptr;
      if (L != nullptr) {
        U[0] += L[3 * 5 + 3];
        U[1] += L[3 * 5 + 4];
        U[2] += L[4 * 5 + 3];
        U[3] += L[4 * 5 + 4];
      }
      for (int j = 0; j < d_; ++j) {
        const double Dr = D(kk, j);
        double r0 = -(R[1 * 5 + 0] * Dr), r1 = -(R[2 * 5 + 0] * Dr);
        if (L != nullptr) {
          const double Dl = D(kk - 1, j);
          r0 -= L[3 * 5 + 0] * Dl;
          r1 -= L[4 * 5 + 0] * Dl;
        }
        zv[j] = r0;
        za[j] = r1;
      }
    };
    double U[4];
    first_zv_.resize(d_);
    first_za_.resize(d_);
    // The last interior knot, then eliminate knot k into knot k - 1 down to knot 2 -> 1.
    own(n_ - 2, n_ - 2 > 1, U, first_zv_.data(), first_za_.data());
    for (int k = n_ - 2; k >= 2; --k) {
      const double* C = seg_[k - 1].m;  // couples knot k - 1 (rows 1,2) and knot k (rows 3,4)
      const double det = U[0] * U[3] - U[1] * U[2];
      const double Ui[4] = {U[3] / det, -U[1] / det, -U[2] / det, U[0] / det};
      // P = O Ui with O = C[1:3, 3:5] (row of knot k - 1, columns of knot k).
      const double o00 = C[1 * 5 + 3], o01 = C[1 * 5 + 4], o10 = C[2 * 5 + 3], o11 = C[2 * 5 + 4];
      const double P[4] = {o00 * Ui[0] + o01 * Ui[2], o00 * Ui[1] + o01 * Ui[3],
                           o10 * Ui[0] + o11 * Ui[2], o10 * Ui[1] + o11 * Ui[3]};
      // O' = C[3:5, 1:3] (row of knot k, columns of knot k - 1).
      const double p00 = C[3 * 5 + 1], p01 = C[3 * 5 + 2], p10 = C[4 * 5 + 1], p11 = C[4 * 5 + 2];
      double Un[4];
      std::vector<double>& zv = first_zv_;
      std::vector<double>& za = first_za_;
      std::vector<double>& nv = first_tv_;
      std::vector<double>& na = first_ta_;
      nv.resize(d_);
      na.resize(d_);
      own(k - 1, k - 1 > 1, Un, nv.data(), na.data());
      Un[0] -= P[0] * p00 + P[1] * p10;
      Un[1] -= P[0] * p01 + P[1] * p11;
      Un[2] -= P[2] * p00 + P[3] * p10;
      Un[3] -= P[2] * p01 + P[3] * p11;
      for (int j = 0; j < d_; ++j) {
        const double z0 = zv[j], z1 = za[j];
        zv[j] = nv[j] - (P[0] * z0 + P[1] * z1);
        za[j] = na[j] - (P[2] * z0 + P[3] * z1);
      }
      std::copy(Un, Un + 4, U);
    }
    std::copy(U, U + 4, first_s_);
  }

  // Minimum-jerk state at knot 1 for the current T_0 (after prepare_first_search).
  void first_min_jerk_states() {
    for (int j = 0; j < d_; ++j) {
      v_[j] = v0_[j];
      a_[j] = a0_[j];
    }
    if (n_ - 2 <= 0) {  // knot 1 is the final rest state
      for (int j = 0; j < d_; ++j) v_[static_cast<std::size_t>(d_) + j] = a_[d_ + j] = 0.0;
      return;
    }
    segment_gram(0);
    const double* L = seg_[0].m;
    const double w00 = first_s_[0] + L[3 * 5 + 3], w01 = first_s_[1] + L[3 * 5 + 4];
    const double w10 = first_s_[2] + L[4 * 5 + 3], w11 = first_s_[3] + L[4 * 5 + 4];
    const double det = w00 * w11 - w01 * w10;
    const double i00 = w11 / det, i01 = -w01 / det, i10 = -w10 / det, i11 = w00 / det;
    for (int j = 0; j < d_; ++j) {
      const double Dl = q_[d_ + j] - q_[j];
      const double r0 =
          first_zv_[j] - (L[3 * 5 + 0] * Dl + L[3 * 5 + 1] * v0_[j] + L[3 * 5 + 2] * a0_[j]);
      const double r1 =
          first_za_[j] - (L[4 * 5 + 0] * Dl + L[4 * 5 + 1] * v0_[j] + L[4 * 5 + 2] * a0_[j]);
      v_[d_ + j] = i00 * r0 + i01 * r1;
      a_[d_ + j] = i10 * r0 + i11 * r1;
    }
  }

  // Picks the shortest first duration from a geometric set of trials that meets the limits
  // (or the one closest to feasible).
  void search_first(bool repair) {
    static constexpr double kLocal[] = {0.6, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0};
    static constexpr double kWide[] = {1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 8.0, 13.0, 21.0};
    if (options_.knot_rule == KnotRule::kMinimumJerk) prepare_first_search();
    const double base = T_[0];
    double best_T = base, best_l = kInf;
    const double* trials = repair ? kWide : kLocal;
    const int count = repair ? 10 : 9;
    const double lo = 0.5 * ref_T_[0], hi = (repair ? 20.0 : 4.0) * ref_T_[0];
    for (int i = 0; i < count; ++i) {
      const double T0 = std::clamp(base * trials[i], lo, hi);
      const double l = first_lambda(T0);
      if (l <= 1.0) {
        best_T = T0;
        best_l = l;
        break;
      }
      if (l < best_l) {
        best_l = l;
        best_T = T0;
      }
    }
    T_[0] = best_T;
  }

  int d_ = 0, n_ = 0;
  TimingOptions options_;
  std::vector<double> inv_v_, inv_a_, inv_j_;
  bool fixed_start_ = false;
  std::vector<double> v0_, a0_;
  std::vector<double> q_, T_, v_, a_, lambda_, best_T_, best_lambda_, best_feasible_T_, ref_T_;
};

// Collapses consecutive duplicate waypoints (all dofs equal within 1e-12): returns the knot
// positions and, per waypoint, its knot index.
std::vector<double> collapse(const std::vector<Eigen::VectorXd>& wps, std::size_t first,
                             const Eigen::VectorXd* start, int d, std::vector<int>& knot_of,
                             int& knots) {
  std::vector<double> q;
  q.reserve((wps.size() - first + 1) * d);
  knots = 0;
  const auto push = [&](const Eigen::VectorXd& w) {
    for (int j = 0; j < d; ++j) q.push_back(w[j]);
    ++knots;
  };
  const auto same_as_last = [&](const Eigen::VectorXd& w) {
    if (knots == 0) return false;
    const double* last = &q[static_cast<std::size_t>(knots - 1) * d];
    for (int j = 0; j < d; ++j) {
      if (std::abs(w[j] - last[j]) > 1e-12 * std::max(1.0, std::abs(w[j]))) return false;
    }
    return true;
  };
  if (start != nullptr) push(*start);
  knot_of.clear();
  for (std::size_t i = first; i < wps.size(); ++i) {
    if (!same_as_last(wps[i])) push(wps[i]);
    knot_of.push_back(knots - 1);
  }
  return q;
}

// Evaluates derivatives 0..3 of one piece at local time tau.
inline void eval_piece(const double* c, double tau, double* out) {
  out[0] = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
  out[1] = c[1] + tau * (2 * c[2] + tau * (3 * c[3] + tau * (4 * c[4] + tau * 5 * c[5])));
  out[2] = 2 * c[2] + tau * (6 * c[3] + tau * (12 * c[4] + tau * 20 * c[5]));
  out[3] = 6 * c[3] + tau * (24 * c[4] + tau * 60 * c[5]);
}

}  // namespace

// ---------------------------------------------------------------------------------------

TimingLimits robot_timing_limits(const core::KinematicModel& robot, double default_velocity,
                                 double acceleration_per_velocity, double jerk_per_acceleration) {
  const auto bad = [](double x) { return !std::isfinite(x) || !(x > 0.0); };
  if (bad(default_velocity) || bad(acceleration_per_velocity) || bad(jerk_per_acceleration)) {
    std::ostringstream os;
    os << "default_velocity " << default_velocity << ", acceleration_per_velocity "
       << acceleration_per_velocity << ", jerk_per_acceleration " << jerk_per_acceleration
       << " (all must be finite and > 0)";
    throw InputError("robot_timing_limits", os.str());
  }
  TimingLimits l;
  const int n = robot.num_dofs();
  l.velocity.resize(n);
  for (int j = 0; j < n; ++j) {
    const double v = robot.velocity_limits()[j];
    l.velocity[j] = std::isfinite(v) && v > 0.0 ? v : default_velocity;
  }
  l.acceleration = acceleration_per_velocity * l.velocity;
  l.jerk = jerk_per_acceleration * l.acceleration;
  return l;
}

double Trajectory::duration() const { return breaks_.empty() ? 0.0 : breaks_.back(); }
int Trajectory::dofs() const { return dofs_; }
const std::vector<double>& Trajectory::waypoint_times() const { return waypoint_times_; }

void Trajectory::sample(double t, Eigen::VectorXd& q, Eigen::VectorXd* qd, Eigen::VectorXd* qdd,
                        Eigen::VectorXd* qddd) const {
  q.resize(dofs_);
  if (qd) qd->resize(dofs_);
  if (qdd) qdd->resize(dofs_);
  if (qddd) qddd->resize(dofs_);
  const int np = num_pieces();
  DEXPBD_DEMAND(np >= 1, "sample() on an empty (default-constructed) trajectory");
  t = std::clamp(t, 0.0, duration());
  int p =
      static_cast<int>(std::upper_bound(breaks_.begin(), breaks_.end(), t) - breaks_.begin()) - 1;
  p = std::clamp(p, 0, np - 1);
  const double tau = t - breaks_[p];
  double out[4];
  for (int j = 0; j < dofs_; ++j) {
    eval_piece(coefficients(p, j), tau, out);
    q[j] = out[0];
    if (qd) (*qd)[j] = out[1];
    if (qdd) (*qdd)[j] = out[2];
    if (qddd) (*qddd)[j] = out[3];
  }
}

Trajectory time_parameterize(const std::vector<Eigen::VectorXd>& waypoints,
                             const TimingLimits& limits, const TimingOptions& options) {
  validate_limits("time_parameterize", limits);
  const auto d = limits.velocity.size();
  validate_waypoints("time_parameterize", waypoints, d, 2);
  const int dofs = static_cast<int>(d);
  std::vector<int> knot_of;
  int knots = 0;
  std::vector<double> q = collapse(waypoints, 0, nullptr, dofs, knot_of, knots);

  Trajectory traj;
  TrajectoryBuilder::start(traj, dofs);
  std::vector<double> knot_times{0.0};
  if (knots < 2) {
    // All waypoints equal: one constant piece of zero duration... represented by a tiny rest
    // piece so sample() works; duration stays 0.
    auto& coeffs = TrajectoryBuilder::coeffs(traj);
    for (int j = 0; j < dofs; ++j) {
      coeffs.push_back(q[j]);
      for (int k = 0; k < 5; ++k) coeffs.push_back(0.0);
    }
    TrajectoryBuilder::breaks(traj).push_back(0.0);
  } else {
    SplineSolver solver(limits, options);
    solver.set_knots(std::move(q), knots, nullptr, nullptr);
    solver.solve(false);
    solver.emit(traj, 0.0, knot_times);
  }
  auto& wt = TrajectoryBuilder::waypoint_times(traj);
  for (int k : knot_of) wt.push_back(knot_times[k]);
  return traj;
}

Trajectory time_parameterize_trapezoidal(const std::vector<Eigen::VectorXd>& waypoints,
                                         const TimingLimits& limits) {
  validate_limits("time_parameterize_trapezoidal", limits);
  const auto d = limits.velocity.size();
  validate_waypoints("time_parameterize_trapezoidal", waypoints, d, 2);
  const int dofs = static_cast<int>(d);
  Trajectory traj;
  TrajectoryBuilder::start(traj, dofs);
  auto& breaks = TrajectoryBuilder::breaks(traj);
  auto& coeffs = TrajectoryBuilder::coeffs(traj);
  auto& wt = TrajectoryBuilder::waypoint_times(traj);
  wt.push_back(0.0);
  double t = 0.0;
  const auto push_piece = [&](const Eigen::VectorXd& q0, const Eigen::VectorXd& delta, double s0,
                              double sd, double sdd, double length) {
    for (int j = 0; j < dofs; ++j) {
      coeffs.push_back(q0[j] + delta[j] * s0);
      coeffs.push_back(delta[j] * sd);
      coeffs.push_back(0.5 * delta[j] * sdd);
      coeffs.push_back(0.0);
      coeffs.push_back(0.0);
      coeffs.push_back(0.0);
    }
    t += length;
    breaks.push_back(t);
  };
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const Eigen::VectorXd delta = waypoints[i + 1] - waypoints[i];
    // Path-parameter limits of the straight segment q = q_i + delta s, s in [0, 1].
    double vs = kInf, as = kInf;
    for (int j = 0; j < dofs; ++j) {
      const double a = std::abs(delta[j]);
      if (a <= 1e-12 * std::max(1.0, std::abs(waypoints[i][j]))) continue;
      vs = std::min(vs, limits.velocity[j] / a);
      as = std::min(as, limits.acceleration[j] / a);
    }
    if (vs == kInf) {  // repeated waypoint
      wt.push_back(t);
      continue;
    }
    if (vs * vs / as < 1.0) {
      const double ta = vs / as, sa = 0.5 * vs * ta, tc = (1.0 - vs * vs / as) / vs;
      push_piece(waypoints[i], delta, 0.0, 0.0, as, ta);
      push_piece(waypoints[i], delta, sa, vs, 0.0, tc);
      push_piece(waypoints[i], delta, 1.0 - sa, vs, -as, ta);
    } else {
      const double ta = std::sqrt(1.0 / as), vp = as * ta;
      push_piece(waypoints[i], delta, 0.0, 0.0, as, ta);
      push_piece(waypoints[i], delta, 0.5, vp, -as, ta);
    }
    wt.push_back(t);
  }
  if (breaks.size() < 2) {
    for (int j = 0; j < dofs; ++j) {
      coeffs.push_back(waypoints[0][j]);
      for (int k = 0; k < 5; ++k) coeffs.push_back(0.0);
    }
    breaks.push_back(0.0);
  }
  return traj;
}

RetimeResult retime(const Trajectory& running, double t_switch,
                    const std::vector<Eigen::VectorXd>& remaining, const TimingLimits& limits,
                    const TimingOptions& options) {
  validate_limits("retime", limits);
  const auto d = limits.velocity.size();
  if (running.dofs() != d || running.num_pieces() < 1) {
    std::ostringstream os;
    os << "running trajectory has " << running.dofs() << " dofs and " << running.num_pieces()
       << " pieces, expected " << d << " dofs and >= 1 piece";
    throw InputError("retime", os.str());
  }
  validate_waypoints("retime", remaining, d, 1);
  if (!std::isfinite(t_switch) || t_switch < 0.0) {
    std::ostringstream os;
    os << "switch time " << t_switch << " must be finite and >= 0";
    throw InputError("retime", os.str());
  }
  const int dofs = static_cast<int>(d);
  t_switch = std::min(t_switch, running.duration());
  Eigen::VectorXd qs, vs, as;
  running.sample(t_switch, qs, &vs, &as);

  RetimeResult result;
  Trajectory& traj = result.trajectory;
  TrajectoryBuilder::start(traj, dofs);
  auto& breaks = TrajectoryBuilder::breaks(traj);
  auto& coeffs = TrajectoryBuilder::coeffs(traj);
  auto& wt = TrajectoryBuilder::waypoint_times(traj);
  // Prefix: the running trajectory on [0, t_switch].
  const auto& rb = running.breakpoints();
  for (int p = 0; p < running.num_pieces() && rb[p] < t_switch; ++p) {
    for (int j = 0; j < dofs; ++j) {
      const double* c = running.coefficients(p, j);
      coeffs.insert(coeffs.end(), c, c + 6);
    }
    breaks.push_back(std::min(rb[p + 1], t_switch));
  }
  for (double w : running.waypoint_times()) {
    if (w <= t_switch) {
      wt.push_back(w);
      ++result.reached_waypoints;
    }
  }
  // New part from the switch state.
  const bool at_rest = vs.lpNorm<Eigen::Infinity>() == 0.0 && as.lpNorm<Eigen::Infinity>() == 0.0;
  std::vector<int> knot_of;
  int knots = 0;
  std::vector<double> q;
  if (at_rest) {
    q = collapse(remaining, 0, &qs, dofs, knot_of, knots);
  } else {
    // The first segment is never collapsed (the robot is moving).
    std::vector<int> rest_of;
    int rest_knots = 0;
    std::vector<double> rest = collapse(remaining, 0, nullptr, dofs, rest_of, rest_knots);
    q.assign(qs.data(), qs.data() + dofs);
    q.insert(q.end(), rest.begin(), rest.end());
    knots = rest_knots + 1;
    for (int k : rest_of) knot_of.push_back(k + 1);
  }
  std::vector<double> knot_times{t_switch};
  if (knots >= 2) {
    std::vector<double> knot_q = q;
    SplineSolver solver(limits, options);
    solver.set_knots(std::move(q), knots, at_rest ? nullptr : vs.data(),
                     at_rest ? nullptr : as.data());
    result.worst_ratio = solver.solve();
    if (result.worst_ratio > 1.0 && options.knot_rule == KnotRule::kMinimumJerk) {
      // Fall back to the local (shape-preserving) rule, which is easier to repair.
      TimingOptions local = options;
      local.knot_rule = KnotRule::kShapePreserving;
      SplineSolver fallback(limits, local);
      fallback.set_knots(std::move(knot_q), knots, at_rest ? nullptr : vs.data(),
                         at_rest ? nullptr : as.data());
      const double worst = fallback.solve();
      const bool better = worst <= 1.0
                              ? fallback.total() < solver.total() || result.worst_ratio > 1.0
                              : worst < result.worst_ratio;
      if (better) {
        result.worst_ratio = worst;
        solver = std::move(fallback);
      }
    }
    result.feasible = result.worst_ratio <= 1.0 + 1e-9;
    solver.emit(traj, t_switch, knot_times);
  }
  for (int k : knot_of) wt.push_back(knot_times[k]);
  if (breaks.size() < 2) {  // nothing moves at all
    for (int j = 0; j < dofs; ++j) {
      coeffs.push_back(qs[j]);
      for (int k = 0; k < 5; ++k) coeffs.push_back(0.0);
    }
    breaks.push_back(t_switch);
  }
  return result;
}

OnlineTimer::OnlineTimer(std::vector<Eigen::VectorXd> waypoints, TimingLimits limits,
                         TimingOptions options)
    : waypoints_(std::move(waypoints)), limits_(std::move(limits)), options_(options) {
  trajectory_ = time_parameterize(waypoints_, limits_, options_);
}

int OnlineTimer::next_waypoint(double t) const {
  const auto& wt = trajectory_.waypoint_times();
  return static_cast<int>(std::upper_bound(wt.begin(), wt.end(), t) - wt.begin());
}

bool OnlineTimer::replace_remaining(double t, const std::vector<Eigen::VectorXd>& remaining) {
  RetimeResult r = retime(trajectory_, t, remaining, limits_, options_);
  waypoints_.resize(r.reached_waypoints);
  waypoints_.insert(waypoints_.end(), remaining.begin(), remaining.end());
  trajectory_ = std::move(r.trajectory);
  return r.feasible;
}

bool OnlineTimer::append(double t, const std::vector<Eigen::VectorXd>& more) {
  const int next = next_waypoint(std::min(t, trajectory_.duration()));
  std::vector<Eigen::VectorXd> remaining(waypoints_.begin() + next, waypoints_.end());
  remaining.insert(remaining.end(), more.begin(), more.end());
  return replace_remaining(t, remaining);
}

// ---------------------------------------------------------------------------------------
// Checks.

bool TrajectoryCheck::ok(double tolerance) const {
  return worst_velocity_ratio <= tolerance && worst_acceleration_ratio <= tolerance &&
         worst_jerk_ratio <= tolerance && max_waypoint_error <= tolerance;
}

namespace {

void validate_check_input(const char* fn, const Trajectory& trajectory,
                          const std::vector<Eigen::VectorXd>& waypoints,
                          const TimingLimits& limits) {
  validate_limits(fn, limits);
  if (trajectory.dofs() != limits.velocity.size() || trajectory.num_pieces() < 1) {
    std::ostringstream os;
    os << "trajectory has " << trajectory.dofs() << " dofs, limits " << limits.velocity.size();
    throw InputError(fn, os.str());
  }
  if (waypoints.size() != trajectory.waypoint_times().size()) {
    std::ostringstream os;
    os << waypoints.size() << " waypoints given, the trajectory passes "
       << trajectory.waypoint_times().size();
    throw InputError(fn, os.str());
  }
  validate_waypoints(fn, waypoints, limits.velocity.size(), 0);
}

double waypoint_error(const Trajectory& trajectory, const std::vector<Eigen::VectorXd>& waypoints) {
  double err = 0.0;
  Eigen::VectorXd q;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    trajectory.sample(trajectory.waypoint_times()[i], q);
    err = std::max(err, (q - waypoints[i]).lpNorm<Eigen::Infinity>());
  }
  return err;
}

// Ratio |value|/limit at the piece boundaries, plus the acceleration jump test.
void boundary_ratios(const Trajectory& tr, const TimingLimits& limits, TrajectoryCheck& c) {
  const int d = tr.dofs();
  const auto& b = tr.breakpoints();
  double out[4], prev[4];
  for (int p = 0; p < tr.num_pieces(); ++p) {
    const double T = b[p + 1] - b[p];
    for (int j = 0; j < d; ++j) {
      for (double tau : {0.0, T}) {
        eval_piece(tr.coefficients(p, j), tau, out);
        c.worst_velocity_ratio =
            std::max(c.worst_velocity_ratio, std::abs(out[1]) / limits.velocity[j] - 1.0);
        c.worst_acceleration_ratio =
            std::max(c.worst_acceleration_ratio, std::abs(out[2]) / limits.acceleration[j] - 1.0);
        c.worst_jerk_ratio = std::max(c.worst_jerk_ratio, std::abs(out[3]) / limits.jerk[j] - 1.0);
      }
      if (p > 0) {
        eval_piece(tr.coefficients(p - 1, j), b[p] - b[p - 1], prev);
        eval_piece(tr.coefficients(p, j), 0.0, out);
        if (std::abs(out[2] - prev[2]) > 1e-9 * limits.acceleration[j]) c.worst_jerk_ratio = kInf;
      }
    }
  }
}

}  // namespace

TrajectoryCheck check_trajectory(const Trajectory& trajectory,
                                 const std::vector<Eigen::VectorXd>& waypoints,
                                 const TimingLimits& limits, double step) {
  validate_check_input("check_trajectory", trajectory, waypoints, limits);
  if (!std::isfinite(step) || !(step > 0.0)) {
    throw InputError("check_trajectory", "step must be finite and > 0");
  }
  TrajectoryCheck c;
  c.worst_velocity_ratio = c.worst_acceleration_ratio = c.worst_jerk_ratio = -1.0;
  const Eigen::ArrayXd iv = limits.velocity.array().inverse();
  const Eigen::ArrayXd ia = limits.acceleration.array().inverse();
  const Eigen::ArrayXd ij = limits.jerk.array().inverse();
  Eigen::VectorXd q, qd, qdd, qddd;
  const double T = trajectory.duration();
  const long n = static_cast<long>(std::floor(T / step));
  for (long i = 0; i <= n + 1; ++i) {
    const double t = std::min(T, static_cast<double>(i) * step);
    trajectory.sample(t, q, &qd, &qdd, &qddd);
    c.worst_velocity_ratio =
        std::max(c.worst_velocity_ratio, (qd.array().abs() * iv).maxCoeff() - 1.0);
    c.worst_acceleration_ratio =
        std::max(c.worst_acceleration_ratio, (qdd.array().abs() * ia).maxCoeff() - 1.0);
    c.worst_jerk_ratio = std::max(c.worst_jerk_ratio, (qddd.array().abs() * ij).maxCoeff() - 1.0);
  }
  boundary_ratios(trajectory, limits, c);
  c.max_waypoint_error = waypoint_error(trajectory, waypoints);
  return c;
}

TrajectoryCheck check_trajectory_analytic(const Trajectory& trajectory,
                                          const std::vector<Eigen::VectorXd>& waypoints,
                                          const TimingLimits& limits) {
  validate_check_input("check_trajectory_analytic", trajectory, waypoints, limits);
  TrajectoryCheck c;
  c.worst_velocity_ratio = c.worst_acceleration_ratio = c.worst_jerk_ratio = -1.0;
  const auto& b = trajectory.breakpoints();
  for (int p = 0; p < trajectory.num_pieces(); ++p) {
    const double T = b[p + 1] - b[p];
    if (!(T > 0.0)) continue;
    for (int j = 0; j < trajectory.dofs(); ++j) {
      const double* k = trajectory.coefficients(p, j);
      const double T2 = T * T, T3 = T2 * T;
      const Peaks pk = poly_peaks(k[1] * T, k[2] * T2, k[3] * T3, k[4] * T3 * T, k[5] * T3 * T2);
      c.worst_velocity_ratio =
          std::max(c.worst_velocity_ratio, pk.v / T / limits.velocity[j] - 1.0);
      c.worst_acceleration_ratio =
          std::max(c.worst_acceleration_ratio, pk.a / T2 / limits.acceleration[j] - 1.0);
      c.worst_jerk_ratio = std::max(c.worst_jerk_ratio, pk.j / T3 / limits.jerk[j] - 1.0);
    }
  }
  boundary_ratios(trajectory, limits, c);
  c.max_waypoint_error = waypoint_error(trajectory, waypoints);
  return c;
}

}  // namespace dexpbd::planning
