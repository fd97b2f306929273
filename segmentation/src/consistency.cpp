#include "dexpbd/segmentation/consistency.hpp"

#include <algorithm>
#include <cstdlib>
#include <string>

#include "activity.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::segmentation {
namespace {

constexpr const char* kSetWhere = "demonstration set";

std::string task_mismatch(const std::string& name, const std::string& task,
                          const std::string& first_name, const std::string& first_task) {
  return "demonstration '" + name + "' is of task '" + task + "' but '" + first_name +
         "' is of task '" + first_task + "'; segment the demonstrations of one task together";
}

}  // namespace

ConsistencyResult select_consistent(const std::vector<Segmentation>& segmentations) {
  if (segmentations.empty())
    throw InputError(kSetWhere, "empty: at least one segmentation is needed");
  const Segmentation& first = segmentations.front();
  for (const Segmentation& s : segmentations)
    if (s.task != first.task)
      throw InputError(kSetWhere,
                       task_mismatch(s.demonstration, s.task, first.demonstration, first.task));
  ConsistencyResult out;
  out.task = first.task;
  std::vector<int> counts;
  for (const Segmentation& s : segmentations) {
    ++out.histogram[s.segment_count()];
    counts.push_back(s.segment_count());
  }
  std::sort(counts.begin(), counts.end());
  const int median = counts[(counts.size() - 1) / 2];
  int best = -1, best_size = 0;
  for (const auto& [count, size] : out.histogram) {
    // The histogram is ascending, so ">=" on equal distance prefers the larger count.
    const bool better = best < 0 || size > best_size ||
                        (size == best_size && std::abs(count - median) <= std::abs(best - median));
    if (better) {
      best = count;
      best_size = size;
    }
  }
  out.segment_count = best;
  const std::string kept_text = std::to_string(best) + " (" + std::to_string(best_size) + " of " +
                                std::to_string(segmentations.size()) + " demonstrations)";
  for (std::size_t i = 0; i < segmentations.size(); ++i) {
    const int c = segmentations[i].segment_count();
    if (c == best) {
      out.kept.push_back(i);
    } else {
      out.rejected.push_back({i, segmentations[i].demonstration, c,
                              std::to_string(c) + " segment" + (c == 1 ? "" : "s") +
                                  ", the kept subset has " + kept_text});
    }
  }
  return out;
}

TaskSegmentation segment_task(const std::vector<capture::Demonstration>& demos,
                              const SegmentationOptions& options) {
  if (demos.empty()) throw InputError(kSetWhere, "empty: at least one demonstration is needed");
  options.validate();
  for (const capture::Demonstration& d : demos) {
    if (d.task != demos.front().task)
      throw InputError(kSetWhere,
                       task_mismatch(d.name, d.task, demos.front().name, demos.front().task));
    if (std::none_of(d.hands.begin(), d.hands.end(), internal::hand_is_usable))
      throw InputError("demonstration '" + d.name + "'",
                       "no hand with finger data (joint angles q or measured fingertip frames) "
                       "and a wrist stream; segmentation needs both for at least one hand");
  }
  TaskSegmentation out;
  for (const capture::Demonstration& d : demos) out.segmentations.push_back(segment(d, options));
  out.consistency = select_consistent(out.segmentations);
  return out;
}

core::Json to_json(const ConsistencyResult& c) {
  core::Json j;
  j["task"] = c.task;
  j["segment_count"] = c.segment_count;
  j["kept"] = c.kept;
  core::Json rejected = core::Json::array();
  for (const Rejection& r : c.rejected)
    rejected.push_back({{"index", r.index},
                        {"name", r.name},
                        {"segment_count", r.segment_count},
                        {"reason", r.reason}});
  j["rejected"] = rejected;
  core::Json histogram = core::Json::object();
  for (const auto& [count, size] : c.histogram) histogram[std::to_string(count)] = size;
  j["histogram"] = histogram;
  return j;
}

core::Json to_json(const TaskSegmentation& t) {
  core::Json segs = core::Json::array();
  for (const Segmentation& s : t.segmentations) segs.push_back(to_json(s));
  return {{"segmentations", segs}, {"consistency", to_json(t.consistency)}};
}

}  // namespace dexpbd::segmentation
