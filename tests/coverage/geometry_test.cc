#include "coverage/geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trowel::coverage {
namespace {

const Ring kSquare{{{0, 0}, {4, 0}, {4, 4}, {0, 4}}};

TEST(CoverageGeometryTest, AreaAndOrientation) {
  EXPECT_DOUBLE_EQ(SignedArea(kSquare), 16.0);
  PolygonWithHoles p{Ring{{{0, 0}, {0, 4}, {4, 4}, {4, 0}}},
                     {Ring{{{1, 1}, {2, 1}, {2, 2}, {1, 2}}}}};
  EXPECT_DOUBLE_EQ(SignedArea(p.outer), -16.0);
  Orient(&p);
  EXPECT_GT(SignedArea(p.outer), 0.0);
  EXPECT_LT(SignedArea(p.holes[0]), 0.0);
  EXPECT_DOUBLE_EQ(Area(p), 15.0);
}

TEST(CoverageGeometryTest, ContainsRespectsHoles) {
  const PolygonWithHoles p{kSquare, {Ring{{{1, 1}, {1, 2}, {2, 2}, {2, 1}}}}};
  EXPECT_TRUE(Contains(p, {3, 3}));
  EXPECT_FALSE(Contains(p, {1.5, 1.5}));
  EXPECT_FALSE(Contains(p, {5, 1}));
}

TEST(CoverageGeometryTest, VerticalSliceOfASquareWithAHole) {
  const Region r = {PolygonWithHoles{kSquare, {Ring{{{1, 1}, {1, 2}, {2, 2}, {2, 1}}}}}};
  const auto through_hole = VerticalSlice(r, 1.5);
  ASSERT_EQ(through_hole.size(), 2u);
  EXPECT_DOUBLE_EQ(through_hole[0].first, 0.0);
  EXPECT_DOUBLE_EQ(through_hole[0].second, 1.0);
  EXPECT_DOUBLE_EQ(through_hole[1].first, 2.0);
  EXPECT_DOUBLE_EQ(through_hole[1].second, 4.0);
  EXPECT_EQ(VerticalSlice(r, 3.0).size(), 1u);
  EXPECT_TRUE(VerticalSlice(r, 5.0).empty());
}

TEST(CoverageGeometryTest, CirclePolygonsBracketTheCircle) {
  const Ring outside = CirclePolygon({1, 2}, 1.0, 32, true);
  const Ring inside = CirclePolygon({1, 2}, 1.0, 32, false);
  EXPECT_GT(SignedArea(outside), M_PI);
  EXPECT_LT(SignedArea(inside), M_PI);
  EXPECT_NEAR(SignedArea(outside), 32 * std::tan(M_PI / 32), 1e-12);
  // A vertex at angle 0, as the reachable region's flat sides rely on.
  EXPECT_DOUBLE_EQ(inside.points[0].y_m, 2.0);
}

TEST(CoverageGeometryTest, RotateRoundTrips) {
  const Ring back = Rotate(Rotate(kSquare, 0.7), -0.7);
  for (size_t i = 0; i < kSquare.points.size(); ++i) {
    EXPECT_NEAR(back.points[i].x_m, kSquare.points[i].x_m, 1e-12);
    EXPECT_NEAR(back.points[i].y_m, kSquare.points[i].y_m, 1e-12);
  }
}

}  // namespace
}  // namespace trowel::coverage
