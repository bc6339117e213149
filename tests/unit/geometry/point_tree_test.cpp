// geometry::PointTree: its radius queries find exactly the points brute force finds, on random
// clouds (uniform, clustered, duplicated, degenerate flat), small and large radii.
#include "slung/geometry/point_tree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace slung::geometry {
namespace {

TEST(PointTree, RadiusQueriesMatchBruteForce) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int cloud = 0; cloud < 8; ++cloud) {
    const int n = cloud == 0 ? 0 : cloud == 1 ? 5 : 200 * cloud * cloud;
    std::vector<Vec3> pts;
    for (int i = 0; i < n; ++i) {
      Vec3 p(10 * u(rng), 10 * u(rng), cloud == 3 ? 0.0 : 3 * u(rng));  // cloud 3: flat
      if (cloud == 4) p = Vec3(std::round(p.x()), std::round(p.y()), 0.5);  // many duplicates
      if (cloud == 5 && i % 2) p = 0.01 * p + Vec3(2, 2, 2);                  // a dense cluster
      pts.push_back(p);
    }
    const PointTree tree(pts);
    EXPECT_EQ(tree.size(), pts.size());
    for (int q = 0; q < 300; ++q) {
      const Vec3 c(12 * u(rng), 12 * u(rng), 4 * u(rng));
      const double r = q % 3 == 0 ? 0.05 : q % 3 == 1 ? 1.0 : 6.0;
      std::vector<int> got, want;
      tree.within(c, r, [&](int i) { got.push_back(i); });
      for (int i = 0; i < n; ++i)
        if ((pts[static_cast<std::size_t>(i)] - c).squaredNorm() <= r * r) want.push_back(i);
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, want) << "cloud " << cloud << " query " << q;
    }
  }
}

}  // namespace
}  // namespace slung::geometry
