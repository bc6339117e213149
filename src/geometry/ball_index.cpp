// Balls with a spatial index; see include/slung/geometry/ball_index.hpp.
#include "slung/geometry/ball_index.hpp"

#include <algorithm>
#include <cmath>

namespace slung::geometry {

BallIndex::BallIndex(const std::vector<Vec3>& centres, const std::vector<double>& radii) {
  std::vector<std::vector<int>> by_class;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const int c = std::max(0, static_cast<int>(std::ceil(std::log2(std::max(radii[i], 1e-3) / 0.25))));
    if (static_cast<int>(by_class.size()) <= c) by_class.resize(c + 1);
    by_class[c].push_back(static_cast<int>(i));
  }
  for (auto& ids : by_class) {
    if (ids.empty()) continue;
    Class cl;
    std::vector<Vec3> pts;
    for (int i : ids) {
      pts.push_back(centres[i]);
      cl.radii.push_back(radii[i]);
      cl.radius = std::max(cl.radius, radii[i]);
    }
    cl.ids = std::move(ids);
    cl.index = std::make_unique<map::PointMap>(std::move(pts), 0.0, "", "");
    classes_.push_back(std::move(cl));
  }
}

BallIndex::~BallIndex() = default;

void BallIndex::within(const Vec3& p, double d, std::vector<int>& out, std::vector<char>& mark) const {
  for (const Class& cl : classes_) {
    buf_.clear();
    cl.index->points_within(p, d + cl.radius, buf_);
    for (std::size_t k : buf_) {
      const int i = cl.ids[k];
      if (mark[i] || (cl.index->points()[k] - p).norm() > d + cl.radii[k]) continue;
      mark[i] = 1;
      out.push_back(i);
    }
  }
}

void bounding_ball(const Obstacle& ob, double z_lo, double z_hi, Vec3& centre, double& radius) {
  switch (ob.shape) {
    case Obstacle::Shape::Ellipsoid:
      centre = ob.center;
      radius = ob.semi_axes.maxCoeff();
      return;
    case Obstacle::Shape::Box:
      centre = 0.5 * (ob.min + ob.max);
      radius = 0.5 * (ob.max - ob.min).norm();
      return;
    case Obstacle::Shape::Cylinder: {
      const double a = std::max(ob.z_min, z_lo), b = std::max(a, std::min(ob.z_max, z_hi));
      centre = Vec3(ob.center.x(), ob.center.y(), 0.5 * (a + b));
      radius = std::hypot(ob.radius, 0.5 * (b - a));
      return;
    }
  }
}

}  // namespace slung::geometry
