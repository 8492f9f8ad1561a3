#pragma once
// A triangle mesh as a small value type (metres), and the checks sign-dependent metrics rely on.
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace unihm {

using MeshVertices = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;      // (V, 3) metres
using MeshFaces = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;  // (F, 3) indices

// A mesh that cannot be used: empty, non-finite vertices, out-of-range faces or faces repeating a
// vertex, non-manifold edges. what() names the problem and the first offending vertex / face / edge.
// Zero-area faces with three distinct indices are accepted (they never change a distance).
class MeshError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct TriangleMesh {
  MeshVertices vertices;
  MeshFaces faces;
};

// Edge statistics: a mesh is closed (watertight) when every undirected edge is shared by exactly two
// faces that traverse it in opposite directions.
struct MeshTopology {
  std::int64_t boundary_edges = 0;     // edges used by one face
  std::int64_t nonmanifold_edges = 0;  // edges used by more than two faces (check_mesh throws on them)
  std::int64_t misoriented_edges = 0;  // edges two faces traverse in the same direction
  bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0; }
};

// Throws MeshError for an empty mesh, non-finite vertices, faces out of range or with a repeated
// index, and non-manifold edges; returns the topology otherwise.
MeshTopology check_mesh(const TriangleMesh& mesh);

}  // namespace unihm
