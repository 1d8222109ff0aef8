// The goal coverage of PushT: the area of the T inside the goal T over the goal T's area, with
// Boost.Geometry's polygon intersection.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pcid::physics {

using Quad = Eigen::Matrix<double, 4, 2>;  // four corners, one per row

// area(union(block) ∩ union(goal)) / area(union(goal)), for shapes whose boxes overlap at most
// along edges (the T's bar and stem share one edge): the intersection's area is then the sum over
// box pairs. Corners may be in either orientation.
double CoverageOf(const std::vector<Quad>& block, const std::vector<Quad>& goal);

}  // namespace pcid::physics
