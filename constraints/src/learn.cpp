// Learning a strategy graph (constraints/learn.hpp).
#include "dexpbd/constraints/learn.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The hand link a hand frame is fixed on.
std::string hand_frame_link(const std::string& frame) {
  if (frame == "wrist" || frame == "palm") return "palm";
  const auto tip = frame.rfind("_tip");
  if (tip != std::string::npos && tip + 4 == frame.size()) return frame.substr(0, tip) + "_distal";
  return frame;
}

// Every demonstration must have the first one's hands and objects.
void check_same_world(const std::vector<capture::Demonstration>& demos) {
  const capture::Demonstration& first = demos.front();
  auto hand_names = [](const capture::Demonstration& d) {
    std::set<std::string> s;
    for (const capture::HandTrack& h : d.hands) s.insert(h.name);
    return s;
  };
  auto object_names = [](const capture::Demonstration& d) {
    std::set<std::string> s;
    for (const capture::ObjectTrack& o : d.objects) s.insert(o.name + " (" + o.object_id + ")");
    return s;
  };
  const auto join = [](const std::set<std::string>& s) {
    std::string out;
    for (const std::string& x : s) out += (out.empty() ? "" : ", ") + x;
    return out.empty() ? std::string("none") : out;
  };
  for (const capture::Demonstration& d : demos) {
    if (hand_names(d) != hand_names(first)) {
      throw InputError("demonstration '" + d.name + "'",
                       "hands {" + join(hand_names(d)) + "} differ from those of '" + first.name +
                           "' {" + join(hand_names(first)) + "}");
    }
    if (object_names(d) != object_names(first)) {
      throw InputError("demonstration '" + d.name + "'",
                       "objects {" + join(object_names(d)) + "} differ from those of '" +
                           first.name + "' {" + join(object_names(first)) + "}");
    }
  }
}

struct PairJob {
  std::size_t segment = 0;
  bool node = false;
  FrameRef a, b;
  PoseQuantity quantity = PoseQuantity::kPosition;
};

int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

DurationInterval interval_of(const std::vector<double>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

}  // namespace

std::string rigid_body_of(const FrameRef& f) {
  if (f.start) return "static";
  switch (f.kind) {
    case FrameRef::Kind::kWorld:
      return "static";
    case FrameRef::Kind::kObject:
      return "object:" + f.model;
    case FrameRef::Kind::kHand:
      return f.model + "." + hand_frame_link(f.frame);
    case FrameRef::Kind::kContact: {
      if (f.model == "table") return "static";
      const auto dot = f.model.find('.');
      if (dot == std::string::npos) return "object:" + f.model;
      return f.model.substr(0, dot) + "." + hand_frame_link(f.model.substr(dot + 1));
    }
  }
  return "?";
}

LearnResult learn_strategy(const std::vector<capture::Demonstration>& all_demos,
                           core::ObjectLibrary& objects, const LearnOptions& options,
                           const LearnProgress& progress) {
  if (options.regions.empty()) throw InputError("learn options", "regions: at least one type");
  LearnResult result;
  const auto t0 = Clock::now();
  result.segmentation = segmentation::segment_task(all_demos, options.segmentation);
  check_same_world(all_demos);
  const segmentation::ConsistencyResult& consistency = result.segmentation.consistency;
  const int num_segments = consistency.segment_count;
  if (num_segments < 1 || consistency.kept.empty()) {
    throw InputError("demonstration set", "no consistent subset with at least one segment");
  }
  if (!options.node_names.empty() && static_cast<int>(options.node_names.size()) != num_segments) {
    throw InputError("learn options", "node_names: " + std::to_string(options.node_names.size()) +
                                          " names given, the demonstrations have " +
                                          std::to_string(num_segments) + " segments");
  }
  result.seconds_segmentation = seconds_since(t0);
  const auto t1 = Clock::now();

  // The kept demonstrations and their frame evaluators.
  std::vector<const capture::Demonstration*> kept;
  for (std::size_t i : consistency.kept) kept.push_back(&all_demos[i]);
  std::vector<FrameEvaluator> evaluators;
  evaluators.reserve(kept.size());
  for (const capture::Demonstration* d : kept) evaluators.emplace_back(*d, objects);
  const capture::Demonstration& first = *kept.front();

  StrategyGraph& graph = result.graph;
  graph.task = first.task;
  for (const capture::HandTrack& h : first.hands) {
    if (!options.hands.empty() &&
        std::find(options.hands.begin(), options.hands.end(), h.name) == options.hands.end()) {
      continue;
    }
    graph.hands.push_back({h.name, h.hand});
  }
  for (const std::string& h : options.hands) {
    if (first.find_hand(h) == nullptr) {
      throw InputError("learn options", "hands: the demonstrations have no hand '" + h + "'");
    }
  }
  for (const capture::ObjectTrack& o : first.objects) {
    GraphObject go{o.name, o.object_id, {}};
    for (const capture::Demonstration* d : kept) {
      const capture::ObjectTrack* t = d->find_object(o.name);
      const auto it = std::find(t->valid.begin(), t->valid.end(), char{1});
      if (it == t->valid.end()) {
        throw InputError("demonstration '" + d->name + "'",
                         "object '" + o.name + "' is never localised");
      }
      go.X_WO_start.push_back(t->X_WO[static_cast<std::size_t>(it - t->valid.begin())]);
    }
    graph.objects.push_back(std::move(go));
  }
  graph.table = first.table;
  graph.obstacles = first.obstacles;

  // Segments of the kept demonstrations.
  std::vector<SegmentSamples> segments(static_cast<std::size_t>(num_segments));
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const segmentation::Segmentation& s = result.segmentation.segmentations[consistency.kept[k]];
    GraphDemonstration gd;
    gd.name = s.demonstration;
    gd.rate_hz = s.rate_hz;
    for (int i = 0; i < num_segments; ++i) {
      segments[static_cast<std::size_t>(i)].begin.push_back(
          s.segments[static_cast<std::size_t>(i)].begin);
      segments[static_cast<std::size_t>(i)].end.push_back(
          s.segments[static_cast<std::size_t>(i)].end);
      gd.segment_begin.push_back(s.segments[static_cast<std::size_t>(i)].begin);
      gd.segment_end.push_back(s.segments[static_cast<std::size_t>(i)].end);
    }
    graph.demonstrations.push_back(std::move(gd));
  }

  // Frames of every segment.
  std::vector<FrameRef> base_frames;
  for (const GraphHand& gh : graph.hands) {
    for (const std::string& f : constrained_hand_frames(*first.find_hand(gh.name))) {
      base_frames.push_back(
          {FrameRef::Kind::kHand, gh.name, f, Eigen::Isometry3d::Identity(), false});
    }
  }
  for (const GraphObject& o : graph.objects) {
    for (const core::ObjectFrame& f : objects.get(o.object_id)->frames) {
      base_frames.push_back(
          {FrameRef::Kind::kObject, o.name, f.label, Eigen::Isometry3d::Identity(), false});
    }
  }
  const auto involves_dropped_hand = [&](const std::string& model) {
    const auto dot = model.find('.');
    if (dot == std::string::npos) return false;
    const std::string hand = model.substr(0, dot);
    return std::none_of(graph.hands.begin(), graph.hands.end(),
                        [&](const GraphHand& h) { return h.name == hand; });
  };

  std::vector<PairJob> jobs;
  std::vector<std::vector<SegmentContact>> held(static_cast<std::size_t>(num_segments));
  result.segments.resize(static_cast<std::size_t>(num_segments));
  for (int i = 0; i < num_segments; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    SegmentLearnReport& rep = result.segments[si];
    rep.index = i + 1;
    std::vector<FrameRef> frames = base_frames;
    std::set<std::string> without_frames;
    for (const SegmentContact& c :
         segment_contacts(evaluators, segments[si], options.segment.contacts, &without_frames)) {
      if (involves_dropped_hand(c.a) || involves_dropped_hand(c.b)) continue;
      held[si].push_back(c);
      if (c.has_frames) {
        frames.push_back(c.a_b);
        frames.push_back(c.b_a);
      }
      rep.contacts.push_back(c.a + "<>" + c.b);
      rep.contact_fractions.push_back(c.fraction);
    }
    rep.contacts_without_frames.assign(without_frames.begin(), without_frames.end());
    std::vector<FrameRef> extended = frames;
    if (options.start_frames) {
      for (const FrameRef& f : frames) {
        FrameRef s = f;
        s.start = true;
        extended.push_back(s);
      }
    }
    if (options.world_frame) extended.push_back(FrameRef{});
    for (const FrameRef& f : frames) rep.frames.push_back(f.id());
    for (const FrameRef& f : extended) rep.extended.push_back(f.id());
    // Warm the evaluators' caches so the workers only read them.
    for (FrameEvaluator& e : evaluators) {
      for (const FrameRef& f : extended) e.cached(f);
    }
    for (const FrameRef& a : frames) {
      for (const FrameRef& b : extended) {
        if (a.id() == b.id()) continue;
        if (options.skip_rigid_pairs && rigid_body_of(a) == rigid_body_of(b)) {
          ++rep.rigid_pairs_skipped;
          continue;
        }
        for (bool node : {true, false}) {
          for (PoseQuantity q : {PoseQuantity::kPosition, PoseQuantity::kOrientation}) {
            jobs.push_back({si, node, a, b, q});
          }
        }
      }
    }
  }

  // Fit every (pair, quantity, region type); workers take jobs in order, results by index.
  std::vector<std::vector<PoseConstraint>> fitted(jobs.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;
  const auto work = [&] {
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      try {
        const PairJob& job = jobs[j];
        std::vector<Eigen::Vector3d> points =
            pose_samples(evaluators, segments[job.segment], job.a, job.b, job.quantity,
                         job.node ? SampleSelection::kEndSamples : SampleSelection::kWholeSegment);
        const int sample_count = static_cast<int>(points.size());
        if (options.hull_reduction && points.size() > 64) {
          // A convex region contains the points iff it contains their hull's vertices.
          core::TriangleMesh hull = core::convex_hull(points);
          if (!hull.vertices.empty()) points = std::move(hull.vertices);
        }
        for (RegionType type : points.empty() ? std::vector<RegionType>{} : options.regions) {
          PoseConstraint c;
          c.quantity = job.quantity;
          c.a = job.a;
          c.b = job.b;
          c.region = fit_region(type, points, options.fit);
          c.samples = sample_count;
          fitted[j].push_back(std::move(c));
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        if (!failure) failure = std::current_exception();
        next = jobs.size();
      }
      const std::size_t d = ++done;
      if (progress && (d % 64 == 0 || d == jobs.size())) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(d, jobs.size());
      }
    }
  };
  const int n_threads =
      std::min<int>(thread_count(options.threads), std::max<int>(1, static_cast<int>(jobs.size())));
  std::vector<std::thread> workers;
  for (int t = 1; t < n_threads; ++t) workers.emplace_back(work);
  work();
  for (std::thread& w : workers) w.join();
  if (failure) std::rethrow_exception(failure);

  // Assemble nodes and arcs in a fixed order: node i's pose constraints, contact, force,
  // configuration constraints; then the arcs likewise.
  graph.nodes.resize(static_cast<std::size_t>(num_segments) + 1);
  graph.nodes[0].name = "start";
  graph.arcs.resize(static_cast<std::size_t>(num_segments));
  for (int i = 0; i < num_segments; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    StrategyNode& node = graph.nodes[si + 1];
    node.name =
        options.node_names.empty() ? "subgoal_" + std::to_string(i + 1) : options.node_names[si];
    StrategyArc& arc = graph.arcs[si];
    arc.from = i;
    arc.to = i + 1;
    std::vector<double> durations, reached;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const capture::Demonstration& d = *kept[k];
      const double dt = 1.0 / d.rate_hz;
      durations.push_back((segments[si].end[k] - segments[si].begin[k]) * dt);
      reached.push_back((segments[si].end[k] - segments[0].begin[k]) * dt);
    }
    arc.duration = interval_of(durations);
    node.reached_after = interval_of(reached);
    for (const SegmentContact& c : held[si]) arc.held_contacts.push_back(c.a + "<>" + c.b);
  }
  int next_id = 0;
  const auto add = [&](std::vector<TaskConstraint>& into, auto&& value) {
    TaskConstraint c;
    c.id = next_id++;
    c.value = std::forward<decltype(value)>(value);
    into.push_back(std::move(c));
  };
  const auto add_segment_constraints = [&](std::vector<TaskConstraint>& into,
                                           const SegmentConstraints& sc) {
    for (const ContactConstraint& c : sc.contacts) {
      if (!involves_dropped_hand(c.a) && !involves_dropped_hand(c.b)) add(into, c);
    }
    for (const ForceConstraint& f : sc.forces) {
      if (!involves_dropped_hand(f.hand + ".")) add(into, f);
    }
    for (const ConfigurationConstraint& q : sc.configurations) {
      if (!involves_dropped_hand(q.hand + ".")) add(into, q);
    }
  };
  for (bool node_pass : {true, false}) {
    for (int i = 0; i < num_segments; ++i) {
      const std::size_t si = static_cast<std::size_t>(i);
      std::vector<TaskConstraint>& into =
          node_pass ? graph.nodes[si + 1].constraints : graph.arcs[si].constraints;
      for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (jobs[j].segment != si || jobs[j].node != node_pass) continue;
        for (PoseConstraint& c : fitted[j]) add(into, std::move(c));
      }
      SegmentConstraintOptions so = options.segment;
      SegmentSamples window = segments[si];
      if (node_pass) {
        // The subgoal's contacts, forces and joint ranges: the segment's last samples.
        for (std::size_t k = 0; k < kept.size(); ++k) {
          const int w =
              std::max(1, static_cast<int>(std::lround(options.node_window_s * kept[k]->rate_hz)));
          window.begin[k] = std::max(window.begin[k], window.end[k] - w);
        }
        so.contacts.min_fraction = options.node_contact_fraction;
      }
      so.selection = SampleSelection::kWholeSegment;
      add_segment_constraints(into, generate_segment_constraints(evaluators, window, so));
    }
  }
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (fitted[j].empty()) ++result.segments[jobs[j].segment].pairs_without_samples;
  }
  for (int i = 0; i < num_segments; ++i) {
    const std::size_t si = static_cast<std::size_t>(i);
    result.segments[si].node_constraints = static_cast<int>(graph.nodes[si + 1].constraints.size());
    result.segments[si].arc_constraints = static_cast<int>(graph.arcs[si].constraints.size());
  }
  result.seconds_constraints = seconds_since(t1);

  core::Json regions = core::Json::array();
  for (RegionType t : options.regions) regions.push_back(std::string(to_string(t)));
  core::Json demos = core::Json::array();
  for (const capture::Demonstration* d : kept) {
    core::Json sources = core::Json::array();
    for (const capture::SourceFile& s : d->provenance) {
      sources.push_back({{"device", s.device}, {"path", s.path}, {"sha256", s.sha256}});
    }
    demos.push_back({{"name", d->name}, {"sources", sources}});
  }
  graph.provenance = {{"made_by", "dexpbd learn"},
                      {"segmentation", options.segmentation.to_json()},
                      {"regions", regions},
                      {"start_frames", options.start_frames},
                      {"world_frame", options.world_frame},
                      {"skip_rigid_pairs", options.skip_rigid_pairs},
                      {"hull_reduction", options.hull_reduction},
                      {"contact_min_fraction", options.segment.contacts.min_fraction},
                      {"node_window_s", options.node_window_s},
                      {"node_contact_fraction", options.node_contact_fraction},
                      {"demonstrations", demos}};
  validate(graph, "learned strategy graph");
  return result;
}

core::Json to_json(const LearnResult& r) {
  core::Json segments = core::Json::array();
  for (const SegmentLearnReport& s : r.segments) {
    core::Json contacts = core::Json::array();
    for (std::size_t i = 0; i < s.contacts.size(); ++i) {
      contacts.push_back({{"contact", s.contacts[i]}, {"fraction", s.contact_fractions[i]}});
    }
    segments.push_back({{"index", s.index},
                        {"frames", s.frames},
                        {"extended_frames", s.extended.size()},
                        {"held_contacts", contacts},
                        {"contacts_without_frames", s.contacts_without_frames},
                        {"node_constraints", s.node_constraints},
                        {"arc_constraints", s.arc_constraints},
                        {"pairs_without_samples", s.pairs_without_samples},
                        {"rigid_pairs_skipped", s.rigid_pairs_skipped}});
  }
  core::Json kept = core::Json::array();
  for (const GraphDemonstration& d : r.graph.demonstrations) kept.push_back(d.name);
  return {{"task", r.graph.task},
          {"segment_count", r.graph.arcs.size()},
          {"demonstrations_kept", kept},
          {"consistency", segmentation::to_json(r.segmentation.consistency)},
          {"segments", segments},
          {"constraints", constraint_counts(r.graph)},
          {"seconds",
           {{"segmentation", r.seconds_segmentation}, {"constraints", r.seconds_constraints}}}};
}

}  // namespace dexpbd::constraints
