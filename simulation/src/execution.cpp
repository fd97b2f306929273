// Executing timed paths in the Bullet world and the time-series file.
#include "dexpbd/simulation/execution.hpp"

#include <chrono>
#include <thread>

#include "dexpbd/core/error.hpp"

namespace dexpbd::simulation {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kFormat[] = "dexpbd.run";
constexpr int kSchemaVersion = 1;

Sample record(const World& world, int segment, const Eigen::VectorXd& q_ref) {
  Sample s;
  s.t = world.time();
  s.segment = segment;
  s.q = world.q();
  s.q_ref = q_ref;
  for (int i = 0; i < world.num_objects(); ++i) s.X_WO.push_back(world.object_pose(i));
  s.contacts = world.contacts();
  return s;
}

}  // namespace

SimulatedRun execute_paths(World& world, const std::vector<TimedPath>& paths,
                           const ExecutionOptions& options,
                           const std::vector<planning::PlanSegment>* segments,
                           const std::function<void(int, int)>& progress) {
  DEXPBD_DEMAND(world.has_robot(), "execute_paths needs a robot");
  DEXPBD_DEMAND(segments == nullptr || segments->size() == paths.size(),
                "segment metadata for every path");
  if (options.record_every < 1) throw InputError("execution options", "record_every must be >= 1");
  if (options.settle_time < 0 || options.hold_time < 0) {
    throw InputError("execution options", "settle_time and hold_time must be >= 0");
  }
  const core::KinematicModel& robot = world.robot();
  SimulatedRun run;
  run.robot = robot.name();
  run.time_step = world.options().time_step;
  run.record_every = options.record_every;
  for (int d = 0; d < robot.num_dofs(); ++d) run.dof_names.push_back(robot.dof_name(d));
  for (int i = 0; i < world.num_objects(); ++i) run.object_names.push_back(world.object_name(i));
  for (const core::Link& l : robot.links()) run.link_names.push_back(l.name);

  const double dt = world.options().time_step;
  const Clock::time_point wall0 = Clock::now();
  const double sim0 = world.time();
  long steps = 0;
  Eigen::VectorXd q_ref = world.q(), qd_ref = Eigen::VectorXd::Zero(robot.num_dofs());
  const auto advance = [&](int segment) {
    world.set_targets(q_ref, qd_ref);
    world.step();
    ++steps;
    if (steps % options.record_every == 0) run.samples.push_back(record(world, segment, q_ref));
    if (options.realtime) {
      const double ahead =
          (world.time() - sim0) - std::chrono::duration<double>(Clock::now() - wall0).count();
      if (ahead > 0) std::this_thread::sleep_for(std::chrono::duration<double>(ahead));
    }
  };
  run.samples.push_back(record(world, -1, q_ref));
  const long settle_steps = std::lround(options.settle_time / dt);
  for (long k = 0; k < settle_steps; ++k) advance(-1);

  bool previous_stopped = false;
  for (std::size_t p = 0; p < paths.size(); ++p) {
    TimedPath retimed;
    if (previous_stopped && paths[p].retimed_from) {
      retimed = paths[p].retimed_from(q_ref);
      retimed.stop = paths[p].stop;
    }
    const TimedPath& path = retimed.sample ? retimed : paths[p];
    SegmentRun sr;
    sr.segment = static_cast<int>(p);
    if (segments) {
      const planning::PlanSegment& ps = (*segments)[p];
      sr.kind = ps.kind;
      sr.arc = ps.arc;
      sr.from = ps.from;
      sr.to = ps.to;
    }
    sr.t_begin = world.time();
    sr.sample_begin = static_cast<int>(run.samples.size());
    const long motion_steps = std::max(1L, std::lround(std::ceil(path.duration / dt - 1e-9)));
    for (long k = 1; k <= motion_steps; ++k) {
      const double t = std::min(path.duration, k * dt);
      path.sample(t, q_ref, qd_ref);
      advance(sr.segment);
      sr.max_tracking_error =
          std::max(sr.max_tracking_error, (world.q() - q_ref).cwiseAbs().maxCoeff());
      if (path.stop && k < motion_steps && path.stop(world)) {
        sr.stopped_early = true;
        break;
      }
    }
    previous_stopped = sr.stopped_early;
    qd_ref.setZero();
    sr.t_motion_end = world.time();
    sr.sample_motion_end = static_cast<int>(run.samples.size());
    const long hold_steps = std::lround(options.hold_time / dt);
    for (long k = 0; k < hold_steps; ++k) advance(sr.segment);
    // The segment's last instant is always recorded.
    if (run.samples.empty() || run.samples.back().t < world.time() - 0.5 * dt) {
      run.samples.push_back(record(world, sr.segment, q_ref));
    }
    sr.t_end = world.time();
    sr.sample_end = static_cast<int>(run.samples.size());
    run.segments.push_back(sr);
    if (progress) progress(static_cast<int>(p) + 1, static_cast<int>(paths.size()));
  }
  run.wall_time = std::chrono::duration<double>(Clock::now() - wall0).count();
  run.simulated_time = world.time() - sim0;
  return run;
}

core::Json to_json(const SimulatedRun& run) {
  core::Json j;
  j["format"] = kFormat;
  j["schema_version"] = kSchemaVersion;
  j["robot"] = run.robot;
  j["time_step_s"] = run.time_step;
  j["record_every"] = run.record_every;
  j["dof_names"] = run.dof_names;
  j["object_names"] = run.object_names;
  j["link_names"] = run.link_names;
  j["wall_time_s"] = run.wall_time;
  j["simulated_time_s"] = run.simulated_time;
  core::Json segs = core::Json::array();
  for (const SegmentRun& s : run.segments) {
    segs.push_back({{"segment", s.segment},
                    {"kind", s.kind},
                    {"arc", s.arc},
                    {"from", s.from},
                    {"to", s.to},
                    {"t_begin", s.t_begin},
                    {"t_motion_end", s.t_motion_end},
                    {"t_end", s.t_end},
                    {"sample_begin", s.sample_begin},
                    {"sample_motion_end", s.sample_motion_end},
                    {"sample_end", s.sample_end},
                    {"max_tracking_error", s.max_tracking_error},
                    {"stopped_early", s.stopped_early}});
  }
  j["segments"] = segs;
  core::Json samples = core::Json::array();
  for (const Sample& s : run.samples) {
    core::Json js;
    js["t"] = s.t;
    js["segment"] = s.segment;
    js["q"] = std::vector<double>(s.q.data(), s.q.data() + s.q.size());
    js["q_ref"] = std::vector<double>(s.q_ref.data(), s.q_ref.data() + s.q_ref.size());
    core::Json poses = core::Json::array();
    for (const Eigen::Isometry3d& X : s.X_WO) poses.push_back(core::pose_to_json(X));
    js["X_WO"] = poses;
    core::Json cs = core::Json::array();
    for (const Contact& c : s.contacts) {
      cs.push_back({{"a", c.a},
                    {"b", c.b},
                    {"p_W", {c.p_W.x(), c.p_W.y(), c.p_W.z()}},
                    {"n_W", {c.n_W.x(), c.n_W.y(), c.n_W.z()}},
                    {"distance", c.distance},
                    {"normal_force", c.normal_force}});
    }
    js["contacts"] = cs;
    samples.push_back(std::move(js));
  }
  j["samples"] = std::move(samples);
  return j;
}

SimulatedRun simulated_run_from_json(const core::Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a JSON object");
  if (!j.contains("format") || j["format"] != kFormat) {
    throw InputError(where + ": format", std::string("expected \"") + kFormat + "\"");
  }
  if (!j.contains("schema_version") || j["schema_version"] != kSchemaVersion) {
    throw InputError(where + ": schema_version",
                     "unsupported (expected " + std::to_string(kSchemaVersion) + ")");
  }
  SimulatedRun run;
  const auto strings = [&](const std::string& key) {
    const core::Json& a = core::require_field(j, key, where);
    if (!a.is_array()) throw InputError(where + ": " + key, "expected an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) {
        throw InputError(where + ": " + key + "[" + std::to_string(i) + "]", "expected a string");
      }
      out.push_back(a[i].get<std::string>());
    }
    return out;
  };
  run.robot = core::require_string(j, "robot", where);
  run.time_step = core::require_number(j, "time_step_s", where);
  run.record_every = static_cast<int>(core::require_number(j, "record_every", where));
  run.dof_names = strings("dof_names");
  run.object_names = strings("object_names");
  run.link_names = strings("link_names");
  run.wall_time = core::require_number(j, "wall_time_s", where);
  run.simulated_time = core::require_number(j, "simulated_time_s", where);
  const core::Json& segs = core::require_field(j, "segments", where);
  if (!segs.is_array()) throw InputError(where + ": segments", "expected an array");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const std::string w = where + ": segments[" + std::to_string(i) + "]";
    const core::Json& s = segs[i];
    SegmentRun r;
    r.segment = static_cast<int>(core::require_number(s, "segment", w));
    r.kind = core::require_string(s, "kind", w);
    r.arc = static_cast<int>(core::require_number(s, "arc", w));
    r.from = static_cast<int>(core::require_number(s, "from", w));
    r.to = static_cast<int>(core::require_number(s, "to", w));
    r.t_begin = core::require_number(s, "t_begin", w);
    r.t_motion_end = core::require_number(s, "t_motion_end", w);
    r.t_end = core::require_number(s, "t_end", w);
    r.sample_begin = static_cast<int>(core::require_number(s, "sample_begin", w));
    r.sample_motion_end = static_cast<int>(core::require_number(s, "sample_motion_end", w));
    r.sample_end = static_cast<int>(core::require_number(s, "sample_end", w));
    r.max_tracking_error = core::require_number(s, "max_tracking_error", w);
    if (s.contains("stopped_early")) {  // optional: runs recorded before the press guard
      if (!s["stopped_early"].is_boolean()) {
        throw InputError(w + ".stopped_early", "expected true or false");
      }
      r.stopped_early = s["stopped_early"].get<bool>();
    }
    run.segments.push_back(r);
  }
  const core::Json& samples = core::require_field(j, "samples", where);
  if (!samples.is_array()) throw InputError(where + ": samples", "expected an array");
  const std::size_t nd = run.dof_names.size(), no = run.object_names.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::string w = where + ": samples[" + std::to_string(i) + "]";
    const core::Json& js = samples[i];
    Sample s;
    s.t = core::require_number(js, "t", w);
    s.segment = static_cast<int>(core::require_number(js, "segment", w));
    s.q = core::vector_from_json(core::require_field(js, "q", w), w + ".q");
    s.q_ref = core::vector_from_json(core::require_field(js, "q_ref", w), w + ".q_ref");
    if (static_cast<std::size_t>(s.q.size()) != nd ||
        static_cast<std::size_t>(s.q_ref.size()) != nd) {
      throw InputError(w + ".q", "expected " + std::to_string(nd) + " values (one per dof)");
    }
    const core::Json& poses = core::require_field(js, "X_WO", w);
    if (!poses.is_array() || poses.size() != no) {
      throw InputError(w + ".X_WO", "expected " + std::to_string(no) + " poses (one per object)");
    }
    for (std::size_t k = 0; k < no; ++k) {
      s.X_WO.push_back(core::pose_from_json(poses[k], w + ".X_WO[" + std::to_string(k) + "]"));
    }
    const core::Json& cs = core::require_field(js, "contacts", w);
    if (!cs.is_array()) throw InputError(w + ".contacts", "expected an array");
    for (std::size_t k = 0; k < cs.size(); ++k) {
      const std::string wc = w + ".contacts[" + std::to_string(k) + "]";
      Contact c;
      c.a = core::require_string(cs[k], "a", wc);
      c.b = core::require_string(cs[k], "b", wc);
      c.p_W = core::vector3_from_json(core::require_field(cs[k], "p_W", wc), wc + ".p_W");
      c.n_W = core::vector3_from_json(core::require_field(cs[k], "n_W", wc), wc + ".n_W");
      c.distance = core::require_number(cs[k], "distance", wc);
      c.normal_force = core::require_number(cs[k], "normal_force", wc);
      for (std::size_t l = 0; l < run.link_names.size(); ++l) {
        if (run.link_names[l] == c.a) c.link = static_cast<int>(l);
      }
      for (std::size_t o = 0; o < no; ++o) {
        if (run.object_names[o] == c.b) c.object_b = static_cast<int>(o);
        if (run.object_names[o] == c.a || (c.link >= 0 && run.object_names[o] == c.b)) {
          c.object = static_cast<int>(o);
        }
      }
      s.contacts.push_back(std::move(c));
    }
    run.samples.push_back(std::move(s));
  }
  return run;
}

void save_run(const SimulatedRun& run, const std::filesystem::path& path) {
  // Compact (one line): a run holds ~10^5-10^6 numbers; pretty printing would triple it.
  core::write_text_file_atomic(to_json(run).dump() + "\n", path);
}

SimulatedRun load_run(const std::filesystem::path& path) {
  return simulated_run_from_json(core::read_json_file(path), path.string());
}

}  // namespace dexpbd::simulation
