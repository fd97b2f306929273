// The committed landmarks (datasets/objects/<id>/landmarks.json) equal the procedure's output.
// Regenerate: DEXPBD_REGENERATE=1 build/tests/landmarks_test
#include <gtest/gtest.h>

#include <cstdlib>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/mapping/evaluation.hpp"

namespace dexpbd::mapping {
namespace {

class Landmarks : public ::testing::TestWithParam<std::string> {};

TEST_P(Landmarks, CommittedEqualsTheProcedure) {
  const std::string id = GetParam();
  const auto object = core::load_object(std::string(DEXPBD_DATASETS_DIR) + "/objects/" + id);
  const core::Json meta = core::read_json_file(object->directory / "object.json");
  const auto shape =
      core::object_shape_class_from_string(meta["shape_class"].get<std::string>(), id);
  const std::vector<Landmark> computed = compute_landmarks(*object, shape);
  const auto file = object->directory / "landmarks.json";
  if (std::getenv("DEXPBD_REGENERATE") != nullptr)
    core::write_json_file_atomic(landmarks_to_json(id, computed), file);
  const std::vector<Landmark> committed = load_landmarks(file);
  ASSERT_EQ(committed.size(), computed.size());
  for (std::size_t i = 0; i < computed.size(); ++i) {
    EXPECT_EQ(committed[i].name, computed[i].name);
    EXPECT_LT((committed[i].position - computed[i].position).norm(), 1e-9) << computed[i].name;
    // Landmarks are mesh vertices.
    double best = 1e9;
    for (const Eigen::Vector3d& v : object->mesh->vertices)
      best = std::min(best, (v - committed[i].position).norm());
    EXPECT_LT(best, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(RealPairs, Landmarks,
                         ::testing::Values("031_spoon", "033_spatula", "030_fork", "065-a_cups",
                                           "065-j_cups", "006_mustard_bottle",
                                           "021_bleach_cleanser"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(LandmarkFile, BadFileIsAnError) {
  EXPECT_THROW(load_landmarks("/nonexistent/landmarks.json"), InputError);
}

}  // namespace
}  // namespace dexpbd::mapping
