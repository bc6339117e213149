// Voxelizing primitives (the warehouse example's OctoMap): a box's voxels are exactly the cells
// whose centres lie within h/2 of it, and every voxel centre is within h/2 of some obstacle.
#include <gtest/gtest.h>

#include <cmath>

#include "slung/geometry/shapes.hpp"
#include "slung/geometry/voxelize.hpp"

namespace slung {
namespace {

TEST(Voxelize, BoxAndCylinderCells) {
  Scenario sc;
  Obstacle box;
  box.shape = Obstacle::Shape::Box;
  box.min = Vec3(0.0, 0.0, 0.0);
  box.max = Vec3(1.0, 0.5, 0.3);
  sc.obstacles.push_back(box);
  const double h = 0.1;
  const auto cells = geometry::occupied_voxels(sc, h);
  // Brute force over a larger grid (centres above the floor z = 0).
  std::size_t want = 0;
  for (int k = 0; k < 20; ++k)
    for (int j = -10; j < 20; ++j)
      for (int i = -10; i < 30; ++i)
        want += geometry::signed_distance(box, Vec3((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h)) <= 0.5 * h;
  EXPECT_EQ(cells.size(), want);
  EXPECT_GE(cells.size(), 10u * 5u * 3u);
  for (const Vec3& c : cells) EXPECT_LE(geometry::signed_distance(box, c), 0.5 * h + 1e-12);
  Obstacle cyl;
  cyl.shape = Obstacle::Shape::Cylinder;
  cyl.center = Vec3(5.0, 5.0, 0.0);
  cyl.radius = 0.3;
  cyl.z_min = 0.0;
  cyl.z_max = 1.0;
  sc.obstacles = {cyl};
  const auto c2 = geometry::occupied_voxels(sc, h);
  EXPECT_GT(c2.size(), 0u);
  int inside = 0;
  for (const Vec3& c : c2) {
    EXPECT_LE(geometry::signed_distance(cyl, c), 0.5 * h + 1e-12);
    inside += geometry::signed_distance(cyl, c) <= 0.0;
  }
  // The cross-section's area / h^2 per layer, roughly (pi 0.3^2 / 0.01 = 28 cells, 10 layers).
  EXPECT_NEAR(inside, 280, 60);
}

}  // namespace
}  // namespace slung
