// Scene::sweep: the first contact of a move with each kind of boundary, the
// stop a margin off it, and the slide along it.
#include "entrap/scene.hpp"

#include <gtest/gtest.h>
#include <cmath>

using namespace entrap;

namespace {

Scene scene_with(std::vector<Obstacle> obstacles) {
  Scene s;
  s.arena = {100, 100};
  s.obstacles = std::move(obstacles);
  s.finalize();
  return s;
}

Obstacle circle(Vec2 c, double r) { return {Circle{c, r}, bounding_box(Circle{c, r})}; }
Obstacle polygon(std::vector<Vec2> v) {
  Polygon p{std::move(v)};
  const Box b = bounding_box(p);
  return {p, b};
}

}  // namespace

TEST(Sweep, FreeMoveIsExact) {
  const Scene s = scene_with({circle({50, 50}, 5)});
  const Vec2 p{10, 10}, q = p + Vec2{0.3, 3.7};
  const SweptMove m = s.sweep(p, q);
  EXPECT_FALSE(m.contact);
  EXPECT_EQ(m.end, q);  // bit for bit
  EXPECT_EQ(m.penetration, 0.0);
}

TEST(Sweep, CircleHeadOnStopsAMarginOff) {
  const Scene s = scene_with({circle({50, 50}, 5)});
  const SweptMove m = s.sweep({40, 50}, {48, 50});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 45 - contact_margin, 1e-12);
  EXPECT_DOUBLE_EQ(m.end.y, 50);  // head on: nothing to slide
  EXPECT_NEAR(m.penetration, 3, 1e-12);
  EXPECT_TRUE(s.segment_clear({40, 50}, m.end));
}

TEST(Sweep, CircleAtASlantSlidesAlongTheTangent) {
  const Scene s = scene_with({circle({50, 50}, 5)});
  const Vec2 p{40, 52};
  const SweptMove m = s.sweep(p, {48, 52});
  EXPECT_TRUE(m.contact);
  EXPECT_TRUE(s.segment_clear(p, m.end));
  EXPECT_TRUE(s.is_free(m.end));
  // Deflected upward (the tangent at the contact point (50 - sqrt 21, 52)),
  // and no farther than the move was long.
  EXPECT_GT(m.end.y, 52);
  EXPECT_LE(norm(m.end - p), 8);
  EXPECT_GT(m.end.x, 50 - std::sqrt(21.0));
}

TEST(Sweep, ConvexThinWallCrossedByOneMove) {
  // 0.5 m thick; the move would end 1.5 m past its far face.
  const Scene s = scene_with({polygon({{10, 20}, {60, 20}, {60, 20.5}, {10, 20.5}})});
  const SweptMove m = s.sweep({30, 18}, {33, 22});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.y, 20 - contact_margin, 1e-12);  // the near side
  EXPECT_NEAR(m.end.x, 33, 1e-9);                    // the slide keeps the x motion
  EXPECT_NEAR(m.penetration, 2, 1e-12);
  EXPECT_TRUE(s.segment_clear({30, 18}, m.end));
}

TEST(Sweep, NonConvexNotchEnteredAndItsInnerFaceMet) {
  // A U open upward: walls x in [40, 41] and [49, 50], floor y in [40, 41].
  const Scene s = scene_with({polygon({{40, 40}, {50, 40}, {50, 60}, {49, 60}, {49, 41}, {41, 41}, {41, 60}, {40, 60}})});
  // Into the notch from above: free.
  const SweptMove in = s.sweep({45, 65}, {45, 61});
  EXPECT_FALSE(in.contact);
  // Inside the notch toward its right inner face: stops off it and slides down.
  const SweptMove m = s.sweep({47, 50}, {51, 48});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 49 - contact_margin, 1e-12);
  EXPECT_NEAR(m.end.y, 48, 1e-9);
  EXPECT_TRUE(s.segment_clear({47, 50}, m.end));
  // Down into the floor at a slant, then along it into the corner: two contacts, stops in the corner.
  const SweptMove c = s.sweep({47, 42}, {53, 38});
  EXPECT_TRUE(c.contact);
  EXPECT_NEAR(c.end.x, 49 - contact_margin, 1e-9);
  EXPECT_NEAR(c.end.y, 41 + contact_margin, 1e-9);
}

TEST(Sweep, WallCornerStopsInTheCorner) {
  const Scene s = scene_with({});
  const SweptMove m = s.sweep({1, 1}, {-2, -1});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, contact_margin, 1e-12);
  EXPECT_NEAR(m.end.y, contact_margin, 1e-12);
  EXPECT_TRUE(s.arena.contains(m.end));
  // Along one wall: slides and keeps the tangential motion.
  const SweptMove w = s.sweep({50, 1}, {54, -2});
  EXPECT_NEAR(w.end.x, 54, 1e-9);
  EXPECT_NEAR(w.end.y, contact_margin, 1e-12);
  EXPECT_NEAR(w.penetration, 2, 1e-12);
}

TEST(Sweep, HeldWhenNoRoomToMove) {
  // An agent a margin off a wall, pushing straight into it: it holds.
  const Scene s = scene_with({polygon({{10, 20}, {60, 20}, {60, 21}, {10, 21}})});
  const Vec2 p{30, 20 - contact_margin};
  const SweptMove m = s.sweep(p, {30, 23});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.y, p.y, 1e-12);
  EXPECT_TRUE(s.segment_clear(p, m.end));
}

TEST(Sweep, LongMovesBeyondTheIndexReachSeeEveryObstacle) {
  // The index answers within 5 m; a 60 m move must still meet a far wall.
  const Scene s = scene_with({polygon({{50, 0.5}, {51, 0.5}, {51, 99.5}, {50, 99.5}})});
  const SweptMove m = s.sweep({20, 50}, {80, 50});
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 50 - contact_margin, 1e-12);
}

// Bodies: the sweep of a disc keeps its whole body off every boundary.

TEST(BodySweep, PolygonEdgeStopsTheSurfaceAMarginOff) {
  const Scene s = scene_with({polygon({{50, 40}, {60, 40}, {60, 60}, {50, 60}})});
  const SweptMove m = s.sweep({40, 50}, {49.8, 50}, 0.5);
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 49.5 - contact_margin, 1e-9);
  EXPECT_DOUBLE_EQ(m.end.y, 50);
  EXPECT_NEAR(m.penetration, 0.3, 1e-9);
  EXPECT_TRUE(s.body_path_clear({40, 50}, m.end, 0.5));
  EXPECT_FALSE(s.body_path_clear({40, 50}, {49.6, 50}, 0.5));
  // radius 0 is the point's sweep, bit for bit.
  EXPECT_EQ(s.sweep({40, 50}, {49.8, 50}, 0.0).end, Vec2(49.8, 50));
}

TEST(BodySweep, RoundedCornerDeflectsTheBody) {
  // A body aimed just past a corner: a point would pass, the disc meets
  // the corner's rounding and slides around it.
  const Scene s = scene_with({polygon({{50, 40}, {60, 40}, {60, 60}, {50, 60}})});
  const Vec2 p{45, 60.3}, q{55, 60.3};
  EXPECT_FALSE(s.sweep(p, q).contact);
  const SweptMove m = s.sweep(p, q, 0.5);
  EXPECT_TRUE(m.contact);
  EXPECT_TRUE(s.body_path_clear(p, m.end, 0.5));
  EXPECT_GE(s.clearance(m.end), 0.5);
  EXPECT_GT(m.end.y, 60.3);  // pushed up by the rounding
}

TEST(BodySweep, CircleGrowsByTheRadius) {
  const Scene s = scene_with({circle({50, 50}, 5)});
  const SweptMove m = s.sweep({40, 50}, {48, 50}, 1.0);
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 44 - contact_margin, 1e-9);
  EXPECT_GE(s.clearance(m.end), 1.0);
}

TEST(BodySweep, WallsShrinkByTheRadius) {
  const Scene s = scene_with({});
  const SweptMove m = s.sweep({2, 50}, {-1, 53}, 0.5);
  EXPECT_TRUE(m.contact);
  EXPECT_NEAR(m.end.x, 0.5 + contact_margin, 1e-9);
  EXPECT_NEAR(m.end.y, 53, 1e-9);  // the rest slides along the wall
  EXPECT_GE(s.clearance(m.end), 0.5);
  EXPECT_FALSE(s.body_path_clear({2, 50}, {0.4, 50}, 0.5));
}

TEST(BodySweep, ManyRandomMovesKeepEveryBodyClear) {
  // A door between two walls and a ring of random moves through and around it.
  const Scene s = scene_with(
      {polygon({{48, 0}, {52, 0}, {52, 47}, {48, 47}}), polygon({{48, 53}, {52, 53}, {52, 100}, {48, 100}}), circle({30, 30}, 4)});
  std::uint64_t z = 12345;
  auto next = [&] {
    z = z * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(z >> 11) / 9007199254740992.0;
  };
  for (double r : {0.0, 0.037, 0.5, 2.0}) {
    Vec2 p{40, 50};
    for (int k = 0; k < 20000; ++k) {
      const Vec2 q = p + Vec2{8 * next() - 4, 8 * next() - 4};
      const SweptMove m = s.sweep(p, q, r);
      ASSERT_TRUE(s.body_path_clear(p, m.end, r)) << "radius " << r << " move " << k;
      ASSERT_GE(s.clearance(m.end), r) << "radius " << r << " move " << k;
      p = m.end;
    }
  }
}
