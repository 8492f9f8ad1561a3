#pragma once
// The CHOIS signed-distance grid (docs/protocol.md 3): n^3 values in unit-cube units, sampled at
// u = -1 + 2k/(n-1) per axis, where u = (p - bbox_centre) * 2 / max_extent; array order [ix][iy][iz]
// (x slowest). Lookup is trilinear with border clamping (torch grid_sample, align_corners=True,
// padding_mode="border"), times max_extent / 2 for metres. Points outside the cube therefore read
// the border value: the grid does not extrapolate.
#include <vector>

#include <Eigen/Core>

#include "metrics/signed_distance.hpp"

namespace unihm {

class SdfGrid {
 public:
  // A user's grid: values (n^3, [ix][iy][iz], unit-cube units) with the mesh bbox centre and
  // max extent it was made for. Throws std::invalid_argument on size / non-finite / extent problems.
  SdfGrid(std::vector<float> values, int n, const Eigen::Vector3f& centre, float max_extent);

  // Samples the exact signed distance of field's mesh (bbox of its vertices) on an n^3 grid.
  static SdfGrid from_field(const SignedDistanceField& field, int n = 256, const SignedDistanceOptions& options = {});

  // Trilinear, border-clamped lookup in metres (negative inside). out has points.rows() entries;
  // a non-finite point gives NaN.
  void lookup(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out) const;

  int n() const { return n_; }
  const Eigen::Vector3f& centre() const { return centre_; }
  float max_extent() const { return max_extent_; }
  const std::vector<float>& values() const { return values_; }  // unit-cube units, [ix][iy][iz]

 private:
  std::vector<float> values_;
  int n_;
  Eigen::Vector3f centre_;
  float max_extent_;
};

}  // namespace unihm
