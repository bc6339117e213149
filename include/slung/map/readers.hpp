#pragma once
// Map file readers (docs/maps.md): point clouds in PLY and PCD (ascii and binary) and OctoMap
// trees (.bt, .ot; through liboctomap). Every problem throws InvalidInput whose message starts
// with the file's path and says what is wrong ("forest.ply: line 4: unknown property type 'flaot'").
#include <memory>
#include <string>
#include <vector>

#include "slung/core/settings.hpp"
#include "slung/core/types.hpp"
#include "slung/map/point_map.hpp"

namespace slung::map {

/// The x, y, z of every vertex of a PLY file (format ascii 1.0, binary_little_endian 1.0 or
/// binary_big_endian 1.0; any scalar property types; other properties and elements skipped).
std::vector<Vec3> read_ply(const std::string& path);

/// The x, y, z of every point of a PCD file (v0.7 and older headers; DATA ascii or binary;
/// binary_compressed is refused). Points with a NaN coordinate (organized clouds) are skipped.
std::vector<Vec3> read_pcd(const std::string& path);

/// The occupied voxels of an OctoMap (.bt: binary OcTree; .ot: any tree liboctomap reads that
/// is an OcTree), expanded to the tree's finest resolution.
struct OctoMapVoxels {
  std::vector<Vec3> centres;   // [m] voxel centres
  double resolution = 0.1;     // [m] voxel edge
};
OctoMapVoxels read_octomap(const std::string& path);

/// The bytes of an OctoMap .bt file (liboctomap's writeBinary) whose occupied voxels are those
/// holding the given points, at `resolution` (the examples' warehouse; written atomically by the
/// caller, io::write_file_atomic).
std::string octomap_bt(const std::vector<Vec3>& occupied, double resolution);

/// The map of `settings` (null when it names no file), with paths relative to `base_dir`.
/// Chooses the reader from the key (point_cloud: by extension .ply or .pcd).
std::shared_ptr<const PointMap> load_map(const SceneMapSettings& settings, const std::string& base_dir);

/// The path a map key resolves to: `path` itself when absolute, else base_dir / path.
std::string resolve_map_path(const std::string& path, const std::string& base_dir);

}  // namespace slung::map
