#include "dexpbd/segmentation/scoring.hpp"

#include <algorithm>
#include <cstdlib>
#include <string>

#include "dexpbd/core/error.hpp"

namespace dexpbd::segmentation {
namespace {

void finish_ratios(BoundaryScore& s) {
  const int found = s.true_positives + s.false_positives;
  const int truth = s.true_positives + s.false_negatives;
  s.precision = found > 0 ? static_cast<double>(s.true_positives) / found : 1.0;
  s.recall = truth > 0 ? static_cast<double>(s.true_positives) / truth : 1.0;
  s.f1 =
      s.precision + s.recall > 0.0 ? 2.0 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
}

void sort_unique(std::vector<int>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

BoundaryScore score_boundaries(std::vector<int> found, std::vector<int> truth, int tolerance) {
  if (tolerance < 0)
    throw InputError("score_boundaries",
                     "tolerance must be >= 0 samples (got " + std::to_string(tolerance) + ")");
  sort_unique(found);
  sort_unique(truth);
  BoundaryScore s;
  s.tolerance = tolerance;
  std::size_t i = 0, j = 0;
  while (i < found.size() && j < truth.size()) {
    if (std::abs(found[i] - truth[j]) <= tolerance) {
      s.matches.emplace_back(found[i], truth[j]);
      ++i;
      ++j;
    } else if (found[i] < truth[j]) {
      ++i;
    } else {
      ++j;
    }
  }
  s.true_positives = static_cast<int>(s.matches.size());
  s.false_positives = static_cast<int>(found.size()) - s.true_positives;
  s.false_negatives = static_cast<int>(truth.size()) - s.true_positives;
  s.found = std::move(found);
  s.truth = std::move(truth);
  finish_ratios(s);
  return s;
}

BoundaryScore score_against_truth(const Segmentation& segmentation,
                                  const capture::synth::GroundTruth& truth, int tolerance) {
  if (segmentation.num_samples != truth.samples)
    throw InputError("demonstration '" + segmentation.demonstration + "'",
                     "has " + std::to_string(segmentation.num_samples) +
                         " samples but the ground truth '" + truth.name + "' has " +
                         std::to_string(truth.samples) +
                         " on its timeline; score a demonstration against its own truth at the "
                         "truth's rate");
  std::vector<int> true_bounds;
  for (std::size_t i = 1; i < truth.begin_sample.size(); ++i)
    true_bounds.push_back(truth.begin_sample[i]);
  BoundaryScore s = score_boundaries(segmentation.boundaries, true_bounds, tolerance);
  s.found_segments = segmentation.segment_count();
  s.true_segments = static_cast<int>(truth.segments.size());
  return s;
}

BoundaryScore pool(const std::vector<BoundaryScore>& scores) {
  if (scores.empty()) throw InputError("pool", "no scores to pool");
  BoundaryScore p;
  p.tolerance = scores.front().tolerance;
  for (const BoundaryScore& s : scores) {
    if (s.tolerance != p.tolerance)
      throw InputError("pool", "scores with different tolerances (" + std::to_string(s.tolerance) +
                                   " and " + std::to_string(p.tolerance) + " samples)");
    p.true_positives += s.true_positives;
    p.false_positives += s.false_positives;
    p.false_negatives += s.false_negatives;
    p.found_segments += s.found_segments;
    p.true_segments += s.true_segments;
  }
  finish_ratios(p);
  return p;
}

core::Json to_json(const BoundaryScore& s) {
  core::Json matches = core::Json::array();
  for (const auto& [f, t] : s.matches) matches.push_back({f, t});
  return {{"tolerance_samples", s.tolerance},
          {"found", s.found},
          {"truth", s.truth},
          {"matches", matches},
          {"true_positives", s.true_positives},
          {"false_positives", s.false_positives},
          {"false_negatives", s.false_negatives},
          {"precision", s.precision},
          {"recall", s.recall},
          {"f1", s.f1},
          {"found_segments", s.found_segments},
          {"true_segments", s.true_segments}};
}

}  // namespace dexpbd::segmentation
