#include "entrap/geometry.hpp"

#include <gtest/gtest.h>

#include <limits>

using namespace entrap;

namespace {
Polygon square() { return {{{0, 0}, {10, 0}, {10, 10}, {0, 10}}}; }
// An L shape: non-convex, with a reflex vertex at (5, 5).
Polygon ell() { return {{{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}}}; }
}  // namespace

TEST(Circle, ClosestPointOutsideInsideAndCentre) {
  const Circle c{{0, 0}, 2};
  auto b = closest_boundary_point(c, {5, 0});
  EXPECT_DOUBLE_EQ(b.point.x, 2);
  EXPECT_DOUBLE_EQ(b.point.y, 0);
  EXPECT_DOUBLE_EQ(b.distance, 3);
  EXPECT_DOUBLE_EQ(b.outward.x, 1);
  b = closest_boundary_point(c, {0, -1});
  EXPECT_DOUBLE_EQ(b.point.y, -2);
  EXPECT_DOUBLE_EQ(b.distance, -1);
  EXPECT_DOUBLE_EQ(b.outward.y, -1);  // outward points out of the obstacle
  b = closest_boundary_point(c, {0, 0});
  EXPECT_DOUBLE_EQ(b.distance, -2);
  EXPECT_DOUBLE_EQ(b.outward.x, 1);  // fixed fallback direction at the centre
  EXPECT_TRUE(inside(c, {1, 1}));
  EXPECT_FALSE(inside(c, {2, 0}));  // boundary is outside
  EXPECT_FALSE(inside(c, {3, 0}));
}

TEST(Polygon, InsideConvexAndNonConvex) {
  EXPECT_TRUE(inside(square(), {5, 5}));
  EXPECT_FALSE(inside(square(), {11, 5}));
  EXPECT_FALSE(inside(square(), {10, 5}));  // on an edge
  EXPECT_FALSE(inside(square(), {0, 0}));   // on a vertex
  EXPECT_TRUE(inside(ell(), {2, 8}));
  EXPECT_TRUE(inside(ell(), {8, 2}));
  EXPECT_FALSE(inside(ell(), {8, 8}));  // in the notch
}

TEST(Polygon, ClosestPointOnEdgeVertexAndInside) {
  auto b = closest_boundary_point(square(), {15, 5});
  EXPECT_DOUBLE_EQ(b.point.x, 10);
  EXPECT_DOUBLE_EQ(b.point.y, 5);
  EXPECT_DOUBLE_EQ(b.distance, 5);
  EXPECT_DOUBLE_EQ(b.outward.x, 1);
  // Nearest to a corner: the vertex, direction along the diagonal.
  b = closest_boundary_point(square(), {13, 14});
  EXPECT_DOUBLE_EQ(b.point.x, 10);
  EXPECT_DOUBLE_EQ(b.point.y, 10);
  EXPECT_DOUBLE_EQ(b.distance, 5);
  EXPECT_DOUBLE_EQ(b.outward.x, 0.6);
  EXPECT_DOUBLE_EQ(b.outward.y, 0.8);
  // Inside: negative distance, outward toward the nearest edge.
  b = closest_boundary_point(square(), {9, 5});
  EXPECT_DOUBLE_EQ(b.distance, -1);
  EXPECT_DOUBLE_EQ(b.point.x, 10);
  EXPECT_DOUBLE_EQ(b.outward.x, 1);
  // On the boundary: zero distance, the edge's outward normal.
  b = closest_boundary_point(square(), {5, 0});
  EXPECT_DOUBLE_EQ(b.distance, 0);
  EXPECT_DOUBLE_EQ(b.outward.y, -1);
}

TEST(Polygon, ClosestPointInNotchOfNonConvex) {
  // In the notch of the L the reflex vertex (5, 5) is nearest.
  auto b = closest_boundary_point(ell(), {7, 8});
  EXPECT_DOUBLE_EQ(b.point.x, 5);
  EXPECT_DOUBLE_EQ(b.point.y, 8);
  EXPECT_DOUBLE_EQ(b.distance, 2);
  b = closest_boundary_point(ell(), {8, 7});
  EXPECT_DOUBLE_EQ(b.point.x, 8);
  EXPECT_DOUBLE_EQ(b.point.y, 5);
  b = closest_boundary_point(ell(), {6, 6});
  EXPECT_DOUBLE_EQ(b.distance, 1);
  // Inside the L's arm.
  b = closest_boundary_point(ell(), {4, 8});
  EXPECT_DOUBLE_EQ(b.distance, -1);
  EXPECT_DOUBLE_EQ(b.outward.x, 1);
}

TEST(Polygon, ClosestPointIsExactOnManySamples) {
  // Brute force: the closest point's distance equals the minimum over a fine
  // sampling of the boundary (up to the sampling step), everywhere around.
  const Polygon p = ell();
  for (double x = -3; x <= 13; x += 0.7)
    for (double y = -3; y <= 13; y += 0.7) {
      const Vec2 q{x, y};
      const auto b = closest_boundary_point(p, q);
      double best = 1e9;
      for (size_t i = 0; i < p.vertices.size(); ++i) {
        const Vec2 a = p.vertices[i], c = p.vertices[(i + 1) % p.vertices.size()];
        for (int k = 0; k <= 1000; ++k) best = std::min(best, norm(a + (c - a) * (k / 1000.0) - q));
      }
      EXPECT_NEAR(std::abs(b.distance), best, 0.006) << x << "," << y;
      EXPECT_EQ(b.distance < 0, inside(p, q)) << x << "," << y;
      EXPECT_NEAR(norm(b.outward), 1.0, 1e-12);
    }
}

TEST(Polygon, Defects) {
  EXPECT_FALSE(polygon_defect(square().vertices));
  EXPECT_FALSE(polygon_defect(ell().vertices));
  EXPECT_NE(polygon_defect({{0, 0}, {1, 1}})->find("at least 3"), std::string::npos);
  EXPECT_NE(polygon_defect({{0, 0}, {1, 1}, {2, 2}})->find("zero area"), std::string::npos);
  EXPECT_NE(polygon_defect({{0, 0}, {0, 0}, {1, 0}, {0, 1}})->find("coincide"), std::string::npos);
  // A bow tie crosses itself.
  EXPECT_NE(polygon_defect({{0, 0}, {10, 10}, {10, 0}, {0, 10}})->find("self-intersecting"), std::string::npos);
  // A vertex touching a non-adjacent edge.
  EXPECT_NE(polygon_defect({{0, 0}, {10, 0}, {10, 10}, {5, 0}, {0, 10}})->find("intersect"), std::string::npos);
}

TEST(Polygon, AreaAndBox) {
  EXPECT_DOUBLE_EQ(signed_area(square().vertices), 100);
  EXPECT_DOUBLE_EQ(signed_area(ell().vertices), 75);
  const Box b = bounding_box(ell());
  EXPECT_DOUBLE_EQ(b.hi.x, 10);
  EXPECT_DOUBLE_EQ(b.distance({13, 14}), 5);
  EXPECT_DOUBLE_EQ(b.distance({5, 5}), 0);
  // The squared distance (the command's rootless first test): each side.
  EXPECT_EQ(b.distance2({13, 14}), 25);
  EXPECT_EQ(b.distance2({-2, 5}), 4);
  EXPECT_EQ(b.distance2({5, -3}), 9);
  EXPECT_EQ(b.distance2({5, 5}), 0);
}

TEST(FirstContact, CircleHeadOnGrazingAndMiss) {
  const Circle c{{0, 0}, 2};
  auto h = first_contact(c, {-5, 0}, {5, 0});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 0.3);  // x = -2
  EXPECT_DOUBLE_EQ(h->normal.x, -1);
  EXPECT_FALSE(first_contact(c, {-5, 0}, {-2.5, 0}));   // stops short
  EXPECT_FALSE(first_contact(c, {-5, 2.5}, {5, 2.5}));  // passes by
  EXPECT_FALSE(first_contact(c, {3, 0}, {6, 0}));       // moving away
  h = first_contact(c, {-5, 1}, {5, 1});                // a chord: enters at (-sqrt 3, 1)
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, (5 - std::sqrt(3.0)) / 10, 1e-15);
  EXPECT_NEAR(h->normal.y, 0.5, 1e-15);
}

TEST(FirstContact, PolygonThinWallEdgeAndVertex) {
  // A wall 0.5 m thick, crossed completely by one move.
  const Polygon wall{{{0, 10}, {20, 10}, {20, 10.5}, {0, 10.5}}};
  auto h = first_contact(wall, {5, 8}, {5, 12});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 0.5);
  EXPECT_DOUBLE_EQ(h->normal.y, -1);         // the face it came from
  h = first_contact(wall, {5, 13}, {5, 9});  // from above: the top face
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 2.5 / 4);
  EXPECT_DOUBLE_EQ(h->normal.y, 1);
  // Through the corner vertex exactly.
  h = first_contact(wall, {-1, 9}, {1, 11});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 0.5);
  // Along the face (parallel, on it) and past the end: no entry.
  EXPECT_FALSE(first_contact(wall, {-5, 10}, {-1, 10}));
  EXPECT_FALSE(first_contact(wall, {21, 8}, {21, 12}));
}

TEST(FirstContact, NonConvexNotch) {
  // The L shape's notch is free space: a move into it is no contact; a move
  // across the notch meets the inner face.
  EXPECT_FALSE(first_contact(ell(), {8, 12}, {8, 6}));
  const auto h = first_contact(ell(), {8, 7}, {2, 7});
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 0.5);  // x = 5, the reflex side
  EXPECT_DOUBLE_EQ(h->normal.x, 1);
}

TEST(SegmentTouches, ExactClosedTests) {
  const Circle c{{0, 0}, 1};
  EXPECT_TRUE(segment_touches(c, {-2, 1}, {2, 1}));  // tangent: touches
  EXPECT_FALSE(segment_touches(c, {-2, 1.0000001}, {2, 1.0000001}));
  EXPECT_TRUE(segment_touches(square(), {5, -1}, {5, 0}));  // ends on an edge
  EXPECT_FALSE(segment_touches(square(), {5, -1}, {5, -1e-9}));
  EXPECT_TRUE(segment_touches(square(), {2, 2}, {3, 3}));    // wholly inside
  EXPECT_TRUE(segment_touches(square(), {-1, -1}, {0, 0}));  // a vertex
  EXPECT_FALSE(segment_touches(ell(), {7, 6}, {9, 9}));      // in the notch
}

// The cells of point grids (the indicators' cells, placement's spacing
// grid): the side is the asked one until the count would pass the cap,
// then half again larger each time; coordinates outside go to edge cells.
TEST(GridCells, SideAndClamp) {
  EXPECT_EQ(cell_side(100.0, 50.0, 10.0, 1024.0), 10.0);  // 11 x 6 cells
  const double side = cell_side(1000.0, 1000.0, 1.0, 100.0);
  EXPECT_LE((1000.0 / side + 1) * (1000.0 / side + 1), 100.0);
  EXPECT_GT((1000.0 / (side / 1.5) + 1) * (1000.0 / (side / 1.5) + 1), 100.0);
  EXPECT_EQ(cell_side(0.0, 0.0, 0.0, 1.0), 1e-9);  // (a single point: one cell, of the smallest side)
  EXPECT_EQ(clamp_cell(-3.0, 10), 0);
  EXPECT_EQ(clamp_cell(std::numeric_limits<double>::quiet_NaN(), 10), 0);
  EXPECT_EQ(clamp_cell(0.0, 10), 0);
  EXPECT_EQ(clamp_cell(3.999, 10), 3);
  EXPECT_EQ(clamp_cell(9.0, 10), 9);
  EXPECT_EQ(clamp_cell(1e300, 10), 9);
}
