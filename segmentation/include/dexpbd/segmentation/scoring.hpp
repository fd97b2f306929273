// Quality of a segmentation against known boundaries (the simulator's ground truth): boundary
// precision, recall and F1 with a tolerance in samples and a one-to-one matching of found to
// true interior boundaries. See docs/segmentation.md#quality.
#pragma once

#include <utility>
#include <vector>

#include "dexpbd/capture/synth.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/segmentation/segmentation.hpp"

namespace dexpbd::segmentation {

struct BoundaryScore {
  int tolerance = 2;                         ///< [samples]
  std::vector<int> found;                    ///< sorted interior boundaries found
  std::vector<int> truth;                    ///< sorted true interior boundaries
  std::vector<std::pair<int, int>> matches;  ///< (found, true) pairs, |found - true| <= tolerance
  int true_positives = 0;
  int false_positives = 0;  ///< found without a partner
  int false_negatives = 0;  ///< true without a partner
  /// tp / (tp + fp); 1 when nothing was found (no false positive).
  double precision = 1.0;
  /// tp / (tp + fn); 1 when there is nothing to find.
  double recall = 1.0;
  /// 2 P R / (P + R); 0 when P + R = 0.
  double f1 = 1.0;
  int found_segments = 0;  ///< segment counts (score_against_truth; 0 from score_boundaries)
  int true_segments = 0;
};

/// One-to-one matching of `found` to `truth` (both sorted and deduplicated first) within
/// ±tolerance samples, of maximum cardinality (a two-pointer sweep: on a line, matching the
/// earliest unmatched pair within tolerance is optimal). @throws InputError if tolerance < 0.
BoundaryScore score_boundaries(std::vector<int> found, std::vector<int> truth, int tolerance = 2);

/// Scores a segmentation against the simulator's ground truth: the true interior boundaries
/// are begin_sample of segments 1..n-1. @throws InputError naming the demonstration when its
/// number of samples differs from the truth's timeline (not the same demonstration or rate).
BoundaryScore score_against_truth(const Segmentation& segmentation,
                                  const capture::synth::GroundTruth& truth, int tolerance = 2);

/// Pooled score: sums of tp / fp / fn (and segment counts), ratios recomputed; the boundary
/// lists are left empty. @throws InputError for an empty list or mixed tolerances.
BoundaryScore pool(const std::vector<BoundaryScore>& scores);

core::Json to_json(const BoundaryScore& score);

}  // namespace dexpbd::segmentation
