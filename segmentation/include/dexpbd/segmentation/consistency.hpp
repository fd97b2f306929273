// Consistency of the segmentations of several demonstrations of one task: the strategy graph
// needs the same number of subgoals in every demonstration, so the largest subset sharing one
// segment count is kept and the others are rejected with their reason. Seed 003, section 6
// ("we take the subset, which has the largest number of learning examples with the same number
// of segments"). See docs/segmentation.md#consistency.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/segmentation/segmentation.hpp"

namespace dexpbd::segmentation {

/// A demonstration left out of the consistent subset.
struct Rejection {
  std::size_t index = 0;  ///< position in the input
  std::string name;       ///< demonstration name
  int segment_count = 0;
  std::string reason;  ///< e.g. "3 segments, the kept subset has 4 (5 of 6 demonstrations)"
};

struct ConsistencyResult {
  std::string task;
  int segment_count = 0;          ///< the kept segment count
  std::vector<std::size_t> kept;  ///< input indices, ascending
  std::vector<Rejection> rejected;
  std::map<int, int> histogram;  ///< segment count -> number of demonstrations
};

/// Keeps the largest subset of segmentations with the same segment count. Ties between counts:
/// the count closest to the median of all counts (the lower median for an even number), then
/// the larger count.
/// @throws InputError when the set is empty or the segmentations belong to different tasks
///   (naming the first demonstration whose task differs from the first one's).
ConsistencyResult select_consistent(const std::vector<Segmentation>& segmentations);

/// Segmentations of a task's demonstrations and their consistent subset.
struct TaskSegmentation {
  std::vector<Segmentation> segmentations;  ///< one per input demonstration, in order
  ConsistencyResult consistency;
};

/// Checks the set first (empty, different tasks, a demonstration without the streams
/// segment() needs: InputError naming it), then segments every demonstration and selects the
/// consistent subset.
TaskSegmentation segment_task(const std::vector<capture::Demonstration>& demos,
                              const SegmentationOptions& options = {});

core::Json to_json(const ConsistencyResult& consistency);
core::Json to_json(const TaskSegmentation& task_segmentation);

}  // namespace dexpbd::segmentation
