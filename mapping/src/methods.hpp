// Internal: the two correspondence methods (src/intrinsic.cpp, src/extrinsic.cpp).
#pragma once

#include "dexpbd/mapping/correspondence.hpp"

namespace dexpbd::mapping::internal {

SurfaceMap intrinsic_correspondence(const Surface& a, const Surface& b,
                                    const IntrinsicOptions& options, std::uint64_t seed);
SurfaceMap extrinsic_correspondence(const Surface& a, const Surface& b,
                                    const ExtrinsicOptions& options, std::uint64_t seed);

/// Vertex adjacency lists (sorted, unique).
std::vector<std::vector<int>> vertex_neighbours(const core::TriangleMesh& mesh);

}  // namespace dexpbd::mapping::internal
