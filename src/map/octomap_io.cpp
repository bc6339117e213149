// OctoMap reading and writing through liboctomap, and the map loader; see
// include/slung/map/readers.hpp.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include "slung/core/error.hpp"
#include "slung/map/readers.hpp"
#include "map_file.hpp"

namespace slung::map {
namespace {

using detail::fail;

/// More occupied voxels than this (after expanding pruned leaves) is refused: 24 bytes each.
constexpr double kMaxVoxels = 5e7;

}  // namespace

OctoMapVoxels read_octomap(const std::string& path) {
  std::ifstream in = detail::open_map_file(path);
  std::string first;
  std::getline(in, first);
  in.clear();
  in.seekg(0);
  std::unique_ptr<octomap::OcTree> tree;
  if (first.rfind("# Octomap OcTree binary file", 0) == 0) {
    tree = std::make_unique<octomap::OcTree>(0.1);
    if (!tree->readBinary(in)) fail(path, "not a valid OctoMap binary (.bt) file (liboctomap could not read its header or data)");
  } else if (first.rfind("# Octomap OcTree file", 0) == 0) {
    std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(in));
    if (!t) fail(path, "not a valid OctoMap (.ot) file (liboctomap could not read its header or data)");
    auto* oc = dynamic_cast<octomap::OcTree*>(t.get());
    if (!oc) fail(path, fmt::format("an OctoMap of type '{}'; only OcTree maps are supported", t->getTreeType()));
    t.release();
    tree.reset(oc);
  } else {
    fail(path, "not an OctoMap file (the first line must be '# Octomap OcTree binary file' or '# Octomap OcTree file')");
  }
  if (in.bad()) fail(path, "error while reading the map file");
  OctoMapVoxels out;
  out.resolution = tree->getResolution();
  if (!(out.resolution > 0.0) || !std::isfinite(out.resolution))
    fail(path, fmt::format("resolution {} must be > 0", out.resolution));
  const unsigned depth = tree->getTreeDepth();
  double count = 0.0;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
    if (tree->isNodeOccupied(*it)) count += std::pow(2.0, 3.0 * (depth - it.getDepth()));
  if (count > kMaxVoxels)
    fail(path, fmt::format("{:.3g} occupied voxels at {} m, more than the limit of {:.3g}", count, out.resolution, kMaxVoxels));
  out.centres.reserve(static_cast<std::size_t>(count));
  const double h = out.resolution;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    const int n = 1 << (depth - it.getDepth());
    const double size = it.getSize();
    const Vec3 lo = Vec3(it.getX(), it.getY(), it.getZ()) - Vec3::Constant(0.5 * size);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) out.centres.push_back(lo + (Vec3(i, j, k) + Vec3::Constant(0.5)) * h);
  }
  for (const Vec3& c : out.centres)
    if (!c.allFinite()) fail(path, "a voxel centre is not finite");
  return out;
}

std::string octomap_bt(const std::vector<Vec3>& occupied, double resolution) {
  octomap::OcTree tree(resolution);
  for (const Vec3& p : occupied) tree.updateNode(octomap::point3d(float(p.x()), float(p.y()), float(p.z())), true, true);
  tree.updateInnerOccupancy();
  tree.prune();
  std::ostringstream out(std::ios::binary);
  tree.writeBinary(out);
  return out.str();
}

std::string resolve_map_path(const std::string& path, const std::string& base_dir) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || base_dir.empty()) return p.lexically_normal().string();
  return (std::filesystem::path(base_dir) / p).lexically_normal().string();
}

std::shared_ptr<const PointMap> load_map(const SceneMapSettings& s, const std::string& base_dir) {
  if (!s.octomap.empty()) {
    const std::string path = resolve_map_path(s.octomap, base_dir);
    OctoMapVoxels v = read_octomap(path);
    return std::make_shared<const PointMap>(std::move(v.centres), 0.5 * std::sqrt(3.0) * v.resolution, path, "octomap");
  }
  if (s.point_cloud.empty()) return nullptr;
  const std::string path = resolve_map_path(s.point_cloud, base_dir);
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::vector<Vec3> pts;
  if (ext == ".ply") pts = read_ply(path);
  else if (ext == ".pcd") pts = read_pcd(path);
  else fail(path, fmt::format("unknown point-cloud extension '{}' (expected .ply or .pcd)", ext));
  return std::make_shared<const PointMap>(std::move(pts), 0.5 * s.resolution, path, "point_cloud");
}

}  // namespace slung::map
