#include "metrics/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace unihm {
namespace {

void check_vertices(const MeshVertices& v) {
  if (v.rows() == 0) throw MeshError("mesh has no vertices");
  for (Eigen::Index i = 0; i < v.rows(); ++i)
    if (!v.row(i).allFinite())
      throw MeshError("mesh vertex " + std::to_string(i) + " is not finite (" + std::to_string(v(i, 0)) + ", " +
                      std::to_string(v(i, 1)) + ", " + std::to_string(v(i, 2)) + ")");
}

void check_face_indices(const MeshFaces& f, Eigen::Index vertex_count) {
  if (f.rows() == 0) throw MeshError("mesh has no faces");
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    for (int k = 0; k < 3; ++k)
      if (f(i, k) < 0 || f(i, k) >= vertex_count)
        throw MeshError("mesh face " + std::to_string(i) + " has vertex index " + std::to_string(f(i, k)) +
                        " out of range [0, " + std::to_string(vertex_count) + ")");
    if (f(i, 0) == f(i, 1) || f(i, 1) == f(i, 2) || f(i, 0) == f(i, 2))
      throw MeshError("mesh face " + std::to_string(i) + " repeats a vertex (" + std::to_string(f(i, 0)) + ", " +
                      std::to_string(f(i, 1)) + ", " + std::to_string(f(i, 2)) + ")");
  }
}

// One directed use of an undirected edge (lo, hi); forward = the face walks lo -> hi.
struct EdgeUse {
  std::int32_t lo, hi, face;
  bool forward;
  bool operator<(const EdgeUse& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face; }
};

// Sorting all 3F edge uses groups each undirected edge; the group size and directions give the topology.
MeshTopology edge_topology(const MeshFaces& f) {
  std::vector<EdgeUse> uses;
  uses.reserve(static_cast<std::size_t>(f.rows()) * 3);
  for (Eigen::Index i = 0; i < f.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = f(i, k), b = f(i, (k + 1) % 3);
      uses.push_back({std::min(a, b), std::max(a, b), static_cast<std::int32_t>(i), a < b});
    }
  std::sort(uses.begin(), uses.end());
  MeshTopology topo;
  for (std::size_t s = 0; s < uses.size();) {
    std::size_t e = s + 1;
    while (e < uses.size() && uses[e].lo == uses[s].lo && uses[e].hi == uses[s].hi) ++e;
    const std::size_t n = e - s;
    if (n == 1) ++topo.boundary_edges;
    if (n == 2 && uses[s].forward == uses[s + 1].forward) ++topo.misoriented_edges;
    if (n > 2)
      throw MeshError("mesh edge (" + std::to_string(uses[s].lo) + ", " + std::to_string(uses[s].hi) + ") is shared by " +
                      std::to_string(n) + " faces (" + std::to_string(uses[s].face) + ", " +
                      std::to_string(uses[s + 1].face) + ", " + std::to_string(uses[s + 2].face) +
                      (n > 3 ? ", ..." : "") + "): non-manifold");
    s = e;
  }
  return topo;
}

}  // namespace

MeshTopology check_mesh(const TriangleMesh& mesh) {
  check_vertices(mesh.vertices);
  check_face_indices(mesh.faces, mesh.vertices.rows());
  return edge_topology(mesh.faces);
}

}  // namespace unihm
