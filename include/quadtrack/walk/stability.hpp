#pragma once
// Static stability (McGhee and Frank, 1968): a walking machine standing on its
// feet is statically stable when the floor projection of its centre of mass
// lies inside the support polygon, the convex hull of the stance feet on the
// floor. The static stability margin is the signed distance from that
// projection to the polygon's boundary: positive inside, negative outside.

#include <Eigen/Core>
#include <vector>

namespace quadtrack {

/// Convex hull of floor points, counter-clockwise, without repeated or
/// collinear vertices (Andrew's monotone chain). One or two vertices for a
/// point or a segment; empty for no points.
std::vector<Eigen::Vector2d> supportPolygon(std::vector<Eigen::Vector2d> feet_W);

/// Signed distance from p to the boundary of the convex polygon `hull`
/// (counter-clockwise, as supportPolygon returns): min over edges of the
/// distance to the edge inside, minus the distance to the polygon outside.
/// A segment or a point has no inside: the margin is minus the distance to it.
/// -inf for an empty polygon (no foot on the floor).
double stabilityMargin(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p);

/// supportPolygon then stabilityMargin.
double stabilityMargin(const std::vector<Eigen::Vector2d>& feet_W, const Eigen::Vector2d& com_W,
                       bool feet_are_hull);

}  // namespace quadtrack
