#pragma once
// Exact distance and signed distance to a triangle mesh on Embree 3 (docs/protocol.md 5). Negative inside.
//
// Closest point: points are bucketed into cells over the mesh's bounding box (grown by half its
// size); a cell keeps the faces that can be nearest to any point in it (one Embree query at its
// centre; crowded cells split into octants whose lists are filtered from their parent's), and each
// point takes the exact double minimum over the few faces that float SIMD bounds cannot rule out
// (metrics/face_candidates.hpp). Points outside the grid: rtcPointQuery from a hint grid's bound.
// An optional cap (e.g. 5 cm for contact) ends the search early.
// Inside: ray parity over several jittered directions (hits de-duplicated, majority vote); valid on
// closed meshes only. A point whose empty ball B(p, |d(p)|) meets its cell centre's B(c, |d(c)|) is on
// the centre's side, so the centre's ray-parity answer (cast once per cell) signs most points;
// the others cast their own rays. Points outside the bounding box are outside.
// On an open mesh sign-dependent calls throw MeshError unless the caller asks for generalised
// winding-number signs.
// A point's result depends only on its cell's data and itself, so not on the thread count.
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "metrics/mesh.hpp"

namespace unihm {

using Points3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;  // (P, 3)

enum class InsideTest { RayParity, WindingNumber };

struct SignedDistanceOptions {
  // Distances beyond the cap are reported as +-max_distance (sign still exact); infinity = no cap.
  float max_distance = std::numeric_limits<float>::infinity();
  InsideTest inside_test = InsideTest::RayParity;
  int parity_rays = 3;  // odd; majority vote
  // When true the cap applies to OUTSIDE points only and inside points get their exact depth: what
  // penetration and contact metrics need (depths inside, "within 5 cm" outside), at capped speed.
  bool cap_outside_only = false;
};

// The fixed unit directions of the parity rays (a Fibonacci sphere under a fixed irrational rotation;
// no RNG, so every run and thread casts the same rays). Public so tests can aim points at edges.
std::vector<Eigen::Vector3d> parity_ray_directions(int count);

class SignedDistanceField {
 public:
  // Validates (check_mesh) and builds the Embree scene. Throws MeshError. Open meshes are accepted:
  // distance() works on them, sign-dependent calls need InsideTest::WindingNumber.
  explicit SignedDistanceField(TriangleMesh mesh);
  ~SignedDistanceField();
  SignedDistanceField(SignedDistanceField&&) noexcept;
  SignedDistanceField& operator=(SignedDistanceField&&) noexcept;

  const TriangleMesh& mesh() const;
  const MeshTopology& topology() const;
  bool is_closed() const { return topology().closed(); }

  // Unsigned distance to the surface, capped at max_distance. out has points.rows() entries.
  void distance(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out,
                float max_distance = std::numeric_limits<float>::infinity()) const;
  // Signed distance, negative inside. Throws MeshError on an open mesh with InsideTest::RayParity.
  void signed_distance(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out,
                       const SignedDistanceOptions& options = {}) const;
  // Inside test alone (1 inside, 0 outside).
  void inside(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>> out,
              const SignedDistanceOptions& options = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unihm
