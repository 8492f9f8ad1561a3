#include "metrics/mesh_primitives.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace unihm {
namespace {

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(what);
}

// Growing vertex / face lists, turned into a TriangleMesh at the end.
struct MeshBuilder {
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  int add(const Eigen::Vector3f& p) {
    v.push_back(p);
    return static_cast<int>(v.size()) - 1;
  }
  void tri(int a, int b, int c) { f.emplace_back(a, b, c); }
  TriangleMesh finish(const Eigen::Vector3f& centre) const {
    TriangleMesh m;
    m.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
    m.faces.resize(static_cast<Eigen::Index>(f.size()), 3);
    for (std::size_t i = 0; i < v.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = (v[i] + centre).transpose();
    for (std::size_t i = 0; i < f.size(); ++i) m.faces.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
    return m;
  }
};

// Surface of revolution about y: profile (radius, y) from the top pole (radius 0) down to the bottom
// pole (radius 0). Ring vertices (r cos t, y, r sin t); the quad winding a-b-c, a-c-d faces outward.
TriangleMesh lathe(const std::vector<std::pair<double, double>>& profile, int segments, const Eigen::Vector3f& centre) {
  MeshBuilder b;
  const int m = static_cast<int>(profile.size()) - 1;
  const int top = b.add(Eigen::Vector3f(0, static_cast<float>(profile[0].second), 0));
  for (int k = 1; k < m; ++k)
    for (int j = 0; j < segments; ++j) {
      const double t = 2.0 * M_PI * j / segments, r = profile[k].first;
      b.add(Eigen::Vector3d(r * std::cos(t), profile[k].second, r * std::sin(t)).cast<float>());
    }
  const int bottom = b.add(Eigen::Vector3f(0, static_cast<float>(profile[m].second), 0));
  auto ring = [&](int k, int j) { return 1 + (k - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    b.tri(top, ring(1, j + 1), ring(1, j));
    for (int k = 1; k + 1 < m; ++k) {
      b.tri(ring(k, j), ring(k, j + 1), ring(k + 1, j + 1));
      b.tri(ring(k, j), ring(k + 1, j + 1), ring(k + 1, j));
    }
    b.tri(ring(m - 1, j), ring(m - 1, j + 1), bottom);
  }
  return b.finish(centre);
}

}  // namespace

TriangleMesh box_mesh(const Eigen::Vector3f& size, const Eigen::Vector3f& centre) {
  require((size.array() > 0).all(), "box_mesh: every size must be > 0");
  MeshBuilder b;
  for (int i = 0; i < 8; ++i)  // corner i: bit 0 -> +x, bit 1 -> +y, bit 2 -> +z
    b.add(Eigen::Vector3f((i & 1 ? 0.5f : -0.5f) * size.x(), (i & 2 ? 0.5f : -0.5f) * size.y(), (i & 4 ? 0.5f : -0.5f) * size.z()));
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = 1 << ((axis + 1) % 3), w = 1 << ((axis + 2) % 3), base = side << axis;
      const int q[4] = {base, base | u, base | u | w, base | w};  // a square loop on that face
      // u x w is +axis, so the loop q faces +axis; reverse it on the negative side.
      if (side == 1) {
        b.tri(q[0], q[1], q[2]);
        b.tri(q[0], q[2], q[3]);
      } else {
        b.tri(q[0], q[2], q[1]);
        b.tri(q[0], q[3], q[2]);
      }
    }
  return b.finish(centre);
}

TriangleMesh icosphere_mesh(float radius, int subdivisions, const Eigen::Vector3f& centre) {
  require(radius > 0 && subdivisions >= 0 && subdivisions <= 8, "icosphere_mesh: radius > 0 and 0 <= subdivisions <= 8");
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                                    {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;  // shared edge -> its new vertex
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return midpoint[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& t : f) {
      const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      next.insert(next.end(), {{t[0], ab, ca}, {t[1], bc, ab}, {t[2], ca, bc}, {ab, bc, ca}});
    }
    f.swap(next);
  }
  MeshBuilder b;
  for (const auto& p : v) b.add((radius * p).cast<float>());
  b.f = f;
  return b.finish(centre);
}

TriangleMesh torus_mesh(float major_radius, float minor_radius, int major_segments, int minor_segments,
                        const Eigen::Vector3f& centre) {
  require(minor_radius > 0 && major_radius > minor_radius && major_segments >= 3 && minor_segments >= 3,
          "torus_mesh: need 0 < minor_radius < major_radius and >= 3 segments each way");
  MeshBuilder b;
  // Tube angle p runs down the outer side (y = -r sin p), as the lathe profile does, so the same
  // quad winding faces outward.
  for (int k = 0; k < minor_segments; ++k)
    for (int j = 0; j < major_segments; ++j) {
      const double p = 2.0 * M_PI * k / minor_segments, t = 2.0 * M_PI * j / major_segments;
      const double rho = major_radius + minor_radius * std::cos(p);
      b.add(Eigen::Vector3d(rho * std::cos(t), -minor_radius * std::sin(p), rho * std::sin(t)).cast<float>());
    }
  auto at = [&](int k, int j) { return (k % minor_segments) * major_segments + (j % major_segments); };
  for (int k = 0; k < minor_segments; ++k)
    for (int j = 0; j < major_segments; ++j) {
      b.tri(at(k, j), at(k, j + 1), at(k + 1, j + 1));
      b.tri(at(k, j), at(k + 1, j + 1), at(k + 1, j));
    }
  return b.finish(centre);
}

TriangleMesh cylinder_mesh(float radius, float half_height, int segments, const Eigen::Vector3f& centre) {
  require(radius > 0 && half_height > 0 && segments >= 3, "cylinder_mesh: radius > 0, half_height > 0, segments >= 3");
  return lathe({{0.0, half_height}, {radius, half_height}, {radius, -half_height}, {0.0, -half_height}}, segments, centre);
}

TriangleMesh capsule_mesh(float radius, float half_height, int segments, int rings, const Eigen::Vector3f& centre) {
  require(radius > 0 && half_height >= 0 && segments >= 3 && rings >= 1, "capsule_mesh: radius > 0, half_height >= 0, segments >= 3, rings >= 1");
  std::vector<std::pair<double, double>> profile;
  for (int k = 0; k <= rings; ++k) {  // top hemisphere, pole to equator
    const double a = 0.5 * M_PI * k / rings;
    profile.emplace_back(radius * std::sin(a), half_height + radius * std::cos(a));
  }
  for (int k = half_height > 0 ? 0 : 1; k <= rings; ++k) {  // bottom hemisphere, equator to pole
    const double a = 0.5 * M_PI * k / rings;
    profile.emplace_back(radius * std::cos(a), -half_height - radius * std::sin(a));
  }
  return lathe(profile, segments, centre);
}

TriangleMesh merge_meshes(const std::vector<TriangleMesh>& parts) {
  Eigen::Index nv = 0, nf = 0;
  for (const auto& p : parts) nv += p.vertices.rows(), nf += p.faces.rows();
  TriangleMesh m;
  m.vertices.resize(nv, 3);
  m.faces.resize(nf, 3);
  Eigen::Index ov = 0, of = 0;
  for (const auto& p : parts) {
    m.vertices.middleRows(ov, p.vertices.rows()) = p.vertices;
    m.faces.middleRows(of, p.faces.rows()) = p.faces.array() + static_cast<std::int32_t>(ov);
    ov += p.vertices.rows(), of += p.faces.rows();
  }
  return m;
}

}  // namespace unihm
