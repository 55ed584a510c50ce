#pragma once
// Inputs whose planar faces rounding breaks: point sets rotated in doubles, as a file of
// rotated coordinates would hold them (the refinement tests of nearly coplanar hulls).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace snowglobe::testing {

// Rotates the x y z triples of xyz in place: by a in the x-y plane, then by b in the y-z
// plane, then by c in the x-z plane (c = 0 leaves the last step exact).
inline void rotate(std::vector<double>& xyz, double a, double b, double c = 0) {
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    double x = xyz[i], y = xyz[i + 1], z = xyz[i + 2], t;
    t = std::cos(a) * x - std::sin(a) * y, y = std::sin(a) * x + std::cos(a) * y, x = t;
    t = std::cos(b) * y - std::sin(b) * z, z = std::sin(b) * y + std::cos(b) * z, y = t;
    t = std::cos(c) * x - std::sin(c) * z, z = std::sin(c) * x + std::cos(c) * z, x = t;
    xyz[i] = x, xyz[i + 1] = y, xyz[i + 2] = z;
  }
}

// The points (i, j, k) / n of the unit cube's surface (an n x n grid on each face); faces
// gets, per point, how many faces it is on (3 at corners, 2 on edges, else 1).
inline std::vector<double> cube_face_grid(int n, std::vector<int>& faces) {
  std::vector<double> xyz;
  faces.clear();
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k)
        if (std::min({i, j, k}) == 0 || std::max({i, j, k}) == n) {
          xyz.insert(xyz.end(), {static_cast<double>(i) / n, static_cast<double>(j) / n, static_cast<double>(k) / n});
          faces.push_back((i % n == 0) + (j % n == 0) + (k % n == 0));
        }
  return xyz;
}

}  // namespace snowglobe::testing
