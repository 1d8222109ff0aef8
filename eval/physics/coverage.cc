#include "eval/physics/coverage.h"

// GCC 12 reports a maybe-uninitialized scale factor inside Boost.Geometry's robustness policy
// (boost/geometry/policies/robustness/rescale_policy.hpp) when intersection() is inlined; the
// value is always set before use. Silenced for this file's Boost.Geometry code only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

namespace pcid::physics {
namespace {

namespace bg = boost::geometry;
using Point = bg::model::d2::point_xy<double>;
using Polygon = bg::model::polygon<Point, /*ClockWise=*/false, /*Closed=*/true>;

Polygon ToPolygon(const Quad& corners) {
  Polygon poly;
  for (int i = 0; i <= 4; ++i)
    bg::append(poly.outer(), Point(corners(i % 4, 0), corners(i % 4, 1)));
  bg::correct(poly);  // orientation and closure as the type declares
  return poly;
}

}  // namespace

double CoverageOf(const std::vector<Quad>& block, const std::vector<Quad>& goal) {
  double inside = 0, goal_area = 0;
  for (const Quad& g : goal) {
    const Polygon gp = ToPolygon(g);
    goal_area += bg::area(gp);
    for (const Quad& b : block) {
      std::vector<Polygon> overlap;
      bg::intersection(ToPolygon(b), gp, overlap);
      for (const Polygon& o : overlap) inside += bg::area(o);
    }
  }
  return inside / goal_area;
}

}  // namespace pcid::physics
#pragma GCC diagnostic pop
