// Map readers against files written by independent tools (plyfile, pypcd4: fixtures/, and
// liboctomap's own writer), malformed files, and the k-d tree queries against brute force.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "slung/core/error.hpp"
#include "slung/map/point_map.hpp"
#include "slung/map/readers.hpp"

namespace slung {
namespace {

const std::string kFixtures = std::string(SLUNG_SOURCE_DIR) + "/tests/unit/map/fixtures/";

std::vector<Vec3> expected_points() {
  std::ifstream in(kFixtures + "expected_points.txt");
  std::vector<Vec3> out;
  double x, y, z;
  while (in >> x >> y >> z) out.emplace_back(x, y, z);
  return out;
}

void expect_same(const std::vector<Vec3>& got, const std::vector<Vec3>& want, double tol) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_LT((got[i] - want[i]).norm(), tol) << "point " << i;
}

TEST(MapReaders, PlyWrittenByPlyfile) {
  const auto want = expected_points();
  ASSERT_EQ(want.size(), 37u);
  for (const char* f : {"cloud_ascii.ply", "cloud_binary_le.ply", "cloud_binary_be.ply", "cloud_double.ply"}) {
    SCOPED_TRACE(f);
    expect_same(map::read_ply(kFixtures + f), want, 1e-6);
  }
}

TEST(MapReaders, PcdWrittenByPypcd4) {
  const auto want = expected_points();
  expect_same(map::read_pcd(kFixtures + "cloud_ascii.pcd"), want, 1e-6);
  expect_same(map::read_pcd(kFixtures + "cloud_binary.pcd"), want, 1e-6);
}

// The message names the file and what is wrong.
void expect_rejected(const std::string& path, const std::string& reason_part) {
  try {
    if (path.ends_with(".ply")) map::read_ply(path);
    else if (path.ends_with(".pcd")) map::read_pcd(path);
    else map::read_octomap(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(reason_part), std::string::npos) << what;
  }
}

std::string tmp_file(const std::string& name, const std::string& contents) {
  const auto dir = std::filesystem::temp_directory_path() / ("slung_map_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string p = (dir / name).string();
  std::ofstream(p, std::ios::binary) << contents;
  return p;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(MapReaders, MalformedFilesAreRejectedNamingFileAndProblem) {
  expect_rejected(tmp_file("compressed.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                                             "HEIGHT 1\nPOINTS 1\nDATA binary_compressed\n"),
                  "binary_compressed is not supported");
  expect_rejected(kFixtures + "missing.ply", "cannot open");
  const std::string ply = slurp(kFixtures + "cloud_binary_le.ply");
  expect_rejected(tmp_file("truncated.ply", ply.substr(0, ply.size() - 200)), "truncated");
  expect_rejected(tmp_file("magic.ply", "plx\nformat ascii 1.0\nend_header\n"), "not a PLY file");
  expect_rejected(tmp_file("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n"),
                  "unknown property type 'flaot'");
  expect_rejected(tmp_file("noz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                      "end_header\n1 2\n"),
                  "no property 'z'");
  expect_rejected(tmp_file("word.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                       "property float z\nend_header\n1 2 abc\n"),
                  "'abc' is not a number");
  expect_rejected(tmp_file("nan.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                      "property float z\nend_header\n1 2 nan\n"),
                  "must be finite");
  expect_rejected(tmp_file("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"), "end_header");
  const std::string pcd = slurp(kFixtures + "cloud_binary.pcd");
  expect_rejected(tmp_file("truncated.pcd", pcd.substr(0, pcd.size() - 40)), "truncated");
  expect_rejected(tmp_file("fields.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                                         "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"),
                  "SIZE 2");
  expect_rejected(tmp_file("points.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
                                         "HEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n"),
                  "truncated");
  expect_rejected(tmp_file("garbage.bt", "# Octomap OcTree binary file\nres 0.1\ngarbage\n"), "not a valid OctoMap");
  expect_rejected(tmp_file("text.ot", "hello\n"), "not an OctoMap file");
}

// OctoMap files written by liboctomap itself (writeBinary for .bt, write for .ot), including a
// pruned leaf that the reader expands to the finest voxels.
TEST(MapReaders, OctomapWrittenByLiboctomap) {
  const double h = 0.1;
  octomap::OcTree tree(h);
  std::set<std::tuple<long, long, long>> want;
  auto key = [&](const Vec3& c) {
    return std::make_tuple(std::lround(c.x() / h * 2), std::lround(c.y() / h * 2), std::lround(c.z() / h * 2));
  };
  // A solid 0.8 m cube (prunes into coarser leaves) and a few single voxels.
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 8; ++k) {
        const octomap::point3d p(0.05f + 0.1f * i, 0.05f + 0.1f * j, 0.05f + 0.1f * k);
        tree.updateNode(p, true);
      }
  for (const auto& p : {octomap::point3d(2.05f, 0.05f, 1.05f), octomap::point3d(-1.05f, 3.05f, 0.25f)})
    tree.updateNode(p, true);
  tree.updateNode(octomap::point3d(-3.05f, -3.05f, 0.05f), false);  // free: not in the map
  tree.updateInnerOccupancy();
  tree.prune();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const int n = static_cast<int>(std::lround(it.getSize() / h));
    const Vec3 lo = Vec3(it.getX(), it.getY(), it.getZ()) - Vec3::Constant(0.5 * it.getSize());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) want.insert(key(lo + (Vec3(i, j, k) + Vec3::Constant(0.5)) * h));
  }
  ASSERT_EQ(want.size(), 512u + 2u);
  const std::string bt = tmp_file("tree.bt", ""), ot = tmp_file("tree.ot", "");
  ASSERT_TRUE(tree.writeBinary(bt));
  ASSERT_TRUE(tree.write(ot));
  for (const std::string& f : {bt, ot}) {
    SCOPED_TRACE(f);
    const map::OctoMapVoxels v = map::read_octomap(f);
    EXPECT_DOUBLE_EQ(v.resolution, h);
    std::set<std::tuple<long, long, long>> got;
    for (const Vec3& c : v.centres) got.insert(key(c));
    EXPECT_EQ(got, want);
    EXPECT_EQ(v.centres.size(), want.size());
  }
  // And octomap_bt (our voxels -> liboctomap's writer) reads back to the same voxels.
  std::vector<Vec3> pts;
  for (const auto& [i, j, k] : want) pts.emplace_back(i * h / 2, j * h / 2, k * h / 2);
  const std::string again = tmp_file("again.bt", map::octomap_bt(pts, h));
  std::set<std::tuple<long, long, long>> got;
  for (const Vec3& c : map::read_octomap(again).centres) got.insert(key(c));
  EXPECT_EQ(got, want);
}

TEST(PointMap, QueriesMatchBruteForce) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Vec3> pts(3000);
  for (auto& p : pts) p = Vec3(u(rng), u(rng), u(rng));
  const map::PointMap m(pts, 0.05, "random", "point_cloud");
  for (int t = 0; t < 200; ++t) {
    const Vec3 q(u(rng) * 1.5, u(rng) * 1.5, u(rng) * 1.5), q2(u(rng), u(rng), u(rng));
    double best = 1e300, best_seg = 1e300;
    const Vec3 ab = q2 - q;
    for (const Vec3& p : pts) {
      best = std::min(best, (p - q).norm());
      const double s = std::clamp((p - q).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best_seg = std::min(best_seg, (q + s * ab - p).norm());
    }
    EXPECT_NEAR(m.distance(q), best - 0.05, 1e-12);
    EXPECT_NEAR(m.segment_distance(q, q2), best_seg - 0.05, 1e-12);
    const double r = 0.1 + 0.4 * (t % 5);
    std::vector<std::size_t> got;
    m.points_within(q, r, got);
    std::sort(got.begin(), got.end());
    std::vector<std::size_t> want;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if ((pts[i] - q).norm() <= r) want.push_back(i);
    EXPECT_EQ(got, want);
    EXPECT_EQ(m.any_within(q, r), !want.empty());
  }
  EXPECT_LE(m.decimated(100).size(), 100u);
  EXPECT_GE(m.decimated(100).size(), 90u);
}

}  // namespace
}  // namespace slung
