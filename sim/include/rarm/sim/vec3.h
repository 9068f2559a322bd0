// SPDX-License-Identifier: Apache-2.0
// A 3-vector in world coordinates (metres), with the few operations the tasks and policies need.
#pragma once

#include <cmath>

namespace rarm::sim {

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, const Vec3& v) { return {s * v.x, s * v.y, s * v.z}; }
inline double norm(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
/// Length of the horizontal (x, y) part.
inline double norm_xy(const Vec3& v) { return std::hypot(v.x, v.y); }

/// The vector at `p` (three consecutive doubles, as MuJoCo stores positions).
inline Vec3 vec3_at(const double* p) { return {p[0], p[1], p[2]}; }

}  // namespace rarm::sim
