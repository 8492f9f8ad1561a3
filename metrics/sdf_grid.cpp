#include "metrics/sdf_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace unihm {

SdfGrid::SdfGrid(std::vector<float> values, int n, const Eigen::Vector3f& centre, float max_extent)
    : values_(std::move(values)), n_(n), centre_(centre), max_extent_(max_extent) {
  if (n < 2) throw std::invalid_argument("SdfGrid: n must be >= 2, got " + std::to_string(n));
  const std::size_t expected = static_cast<std::size_t>(n) * n * n;
  if (values_.size() != expected)
    throw std::invalid_argument("SdfGrid: " + std::to_string(values_.size()) + " values for an n = " + std::to_string(n) +
                                " grid (expected " + std::to_string(expected) + ")");
  if (!(max_extent > 0) || !std::isfinite(max_extent)) throw std::invalid_argument("SdfGrid: max_extent must be finite and > 0");
  if (!centre.allFinite()) throw std::invalid_argument("SdfGrid: centre is not finite");
  for (std::size_t i = 0; i < values_.size(); ++i)
    if (!std::isfinite(values_[i])) throw std::invalid_argument("SdfGrid: value " + std::to_string(i) + " is not finite");
}

SdfGrid SdfGrid::from_field(const SignedDistanceField& field, int n, const SignedDistanceOptions& options) {
  if (n < 2 || n > 1024) throw std::invalid_argument("SdfGrid: n must be in [2, 1024], got " + std::to_string(n));
  const auto& v = field.mesh().vertices;
  const Eigen::Vector3f lo = v.colwise().minCoeff(), hi = v.colwise().maxCoeff();
  const Eigen::Vector3f centre = 0.5f * (lo + hi);
  const float max_extent = (hi - lo).maxCoeff();
  if (!(max_extent > 0)) throw MeshError("SdfGrid: the mesh has zero extent");
  const float half = 0.5f * max_extent;
  // One x slab of n^2 points at a time keeps memory at n^2 while the field parallelises inside.
  std::vector<float> values(static_cast<std::size_t>(n) * n * n);
  Points3f slab(static_cast<Eigen::Index>(n) * n, 3);
  auto coord = [&](int k) { return -1.0f + 2.0f * static_cast<float>(k) / static_cast<float>(n - 1); };
  for (int ix = 0; ix < n; ++ix) {
    for (int iy = 0; iy < n; ++iy)
      for (int iz = 0; iz < n; ++iz)
        slab.row(static_cast<Eigen::Index>(iy) * n + iz) = centre.transpose() + half * Eigen::RowVector3f(coord(ix), coord(iy), coord(iz));
    Eigen::Map<Eigen::VectorXf> out(values.data() + static_cast<std::size_t>(ix) * n * n, static_cast<Eigen::Index>(n) * n);
    field.signed_distance(slab, out, options);
    out /= half;  // metres -> unit-cube units, as CHOIS stores them
  }
  return SdfGrid(std::move(values), n, centre, max_extent);
}

void SdfGrid::lookup(const Eigen::Ref<const Points3f>& points, Eigen::Ref<Eigen::VectorXf> out) const {
  if (out.size() != points.rows()) throw std::invalid_argument("SdfGrid::lookup: output size differs from the point count");
  const float scale = 2.0f / max_extent_, last = static_cast<float>(n_ - 1);
  const std::size_t n = static_cast<std::size_t>(n_);
  const Eigen::Index count = points.rows();
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < count; ++i) {
    if (!points.row(i).allFinite()) {  // no cell to read: say so rather than read a border
      out[i] = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    float g[3];
    std::size_t i0[3];
    float w[3];
    for (int a = 0; a < 3; ++a) {
      const float u = (points(i, a) - centre_[a]) * scale;        // unit cube
      g[a] = std::clamp((u + 1.0f) * 0.5f * last, 0.0f, last);  // grid index, border clamp
      const float f = std::min(std::floor(g[a]), last - 1.0f);
      i0[a] = static_cast<std::size_t>(f);
      w[a] = g[a] - f;
    }
    float acc = 0.0f;
    for (int c = 0; c < 8; ++c) {
      const std::size_t ix = i0[0] + (c & 1), iy = i0[1] + ((c >> 1) & 1), iz = i0[2] + ((c >> 2) & 1);
      const float wc = (c & 1 ? w[0] : 1 - w[0]) * ((c >> 1) & 1 ? w[1] : 1 - w[1]) * ((c >> 2) & 1 ? w[2] : 1 - w[2]);
      acc += wc * values_[(ix * n + iy) * n + iz];
    }
    out[i] = acc * (0.5f * max_extent_);
  }
}

}  // namespace unihm
