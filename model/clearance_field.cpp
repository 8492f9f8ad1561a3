#include "model/clearance_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace unihm {
namespace {

std::int64_t floor_div(std::int64_t a, std::int64_t b) {  // b > 0
  const std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

// Squared distances (cells) from every cell of an (nx, nz) plan to the nearest cell with feature[i]
// set (Meijster, Roerdink & Hesselink 2000): a scan along z per row, then lower envelopes along x.
std::vector<std::int64_t> squared_distances(const std::vector<std::uint8_t>& feature, int nx, int nz) {
  const std::int64_t inf = static_cast<std::int64_t>(nx) + nz;  // beyond any real distance
  std::vector<std::int64_t> g(feature.size()), d2(feature.size());
  for (int ix = 0; ix < nx; ++ix) {
    std::int64_t* row = g.data() + static_cast<std::size_t>(ix) * nz;
    const std::uint8_t* f = feature.data() + static_cast<std::size_t>(ix) * nz;
    row[0] = f[0] ? 0 : inf;
    for (int iz = 1; iz < nz; ++iz) row[iz] = f[iz] ? 0 : std::min(inf, row[iz - 1] + 1);
    for (int iz = nz - 2; iz >= 0; --iz) row[iz] = std::min(row[iz], row[iz + 1] + 1);
  }
  std::vector<std::int64_t> s(static_cast<std::size_t>(nx)), t(static_cast<std::size_t>(nx));
  for (int iz = 0; iz < nz; ++iz) {
    auto gv = [&](std::int64_t i) { return g[static_cast<std::size_t>(i) * nz + iz]; };
    auto f = [&](std::int64_t x, std::int64_t i) { return (x - i) * (x - i) + gv(i) * gv(i); };
    auto sep = [&](std::int64_t i, std::int64_t u) {
      return floor_div(u * u - i * i + gv(u) * gv(u) - gv(i) * gv(i), 2 * (u - i));
    };
    int q = 0;
    s[0] = t[0] = 0;
    for (std::int64_t u = 1; u < nx; ++u) {
      while (q >= 0 && f(t[q], s[q]) > f(t[q], u)) --q;
      if (q < 0) {
        q = 0;
        s[0] = u;
      } else {
        const std::int64_t w = 1 + sep(s[q], u);
        if (w < nx) {
          ++q;
          s[q] = u;
          t[q] = w;
        }
      }
    }
    for (std::int64_t u = nx - 1; u >= 0; --u) {
      d2[static_cast<std::size_t>(u) * nz + iz] = f(u, s[q]);
      if (u == t[q]) --q;
    }
  }
  return d2;
}

}  // namespace

ClearanceField ClearanceField::from_grid(const VoxelGridView& grid, const Eigen::Vector3f& min_corner, float voxel,
                                         float min_height) {
  if (!(voxel > 0) || !std::isfinite(voxel))
    throw std::invalid_argument("clearance field: voxel size must be positive, got " + std::to_string(voxel));
  if (grid.data == nullptr || grid.nx < 1 || grid.ny < 1 || grid.nz < 1)
    throw std::invalid_argument("clearance field: the occupancy grid is empty");
  ClearanceField c;
  c.nx_ = static_cast<int>(grid.nx);
  c.nz_ = static_cast<int>(grid.nz);
  c.x0_ = min_corner.x();
  c.z0_ = min_corner.z();
  c.voxel_ = voxel;
  // The lowest layer whose centre min_corner.y + (iy + 0.5) voxel is at or above min_height.
  const double first = std::ceil((static_cast<double>(min_height) - min_corner.y()) / voxel - 0.5);
  const std::int64_t iy0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(first));
  const std::size_t cells = static_cast<std::size_t>(c.nx_) * c.nz_;
  std::vector<std::uint8_t> occupied(cells, 0), free(cells, 0);
  std::size_t n_occupied = 0;
  for (std::int64_t ix = 0; ix < grid.nx; ++ix)
    for (std::int64_t iz = 0; iz < grid.nz; ++iz) {
      bool any = false;
      for (std::int64_t iy = iy0; iy < grid.ny && !any; ++iy) any = grid.data[(ix * grid.ny + iy) * grid.nz + iz] != 0;
      const std::size_t k = static_cast<std::size_t>(ix) * c.nz_ + iz;
      occupied[k] = any;
      free[k] = !any;
      n_occupied += any;
    }
  c.values_.assign(cells, 0.0f);
  c.usable_ = n_occupied > 0 && n_occupied < cells && c.nx_ > 1 && c.nz_ > 1;
  if (!c.usable_) return c;
  const std::vector<std::int64_t> to_occupied = squared_distances(occupied, c.nx_, c.nz_);
  const std::vector<std::int64_t> to_free = squared_distances(free, c.nx_, c.nz_);
  for (std::size_t k = 0; k < cells; ++k) {
    const double d = occupied[k] ? -std::sqrt(static_cast<double>(to_free[k])) : std::sqrt(static_cast<double>(to_occupied[k]));
    c.values_[k] = static_cast<float>(d * static_cast<double>(voxel));
  }
  return c;
}

float ClearanceField::sample(float x, float z, float& grad_x, float& grad_z) const {
  float gx = (x - x0_) / voxel_ - 0.5f, gz = (z - z0_) / voxel_ - 0.5f;
  gx = std::min(std::max(gx, 0.0f), static_cast<float>(nx_ - 1));
  gz = std::min(std::max(gz, 0.0f), static_cast<float>(nz_ - 1));
  const int a = std::min(static_cast<int>(std::floor(gx)), nx_ - 2), c = std::min(static_cast<int>(std::floor(gz)), nz_ - 2);
  const float fx = gx - static_cast<float>(a), fz = gz - static_cast<float>(c);
  const float v00 = value(a, c), v01 = value(a, c + 1), v10 = value(a + 1, c), v11 = value(a + 1, c + 1);
  const float top = v00 * (1.0f - fz) + v01 * fz, bottom = v10 * (1.0f - fz) + v11 * fz;
  grad_x = (bottom - top) / voxel_;
  grad_z = ((v01 - v00) * (1.0f - fx) + (v11 - v10) * fx) / voxel_;
  return top * (1.0f - fx) + bottom * fx;
}

void clearance_push(const ClearanceField& field, float margin, const Eigen::Ref<const Eigen::MatrixX2f>& xz,
                    Eigen::Ref<Eigen::MatrixX2f> delta) {
  delta.setZero();
  if (!field.usable()) return;
  for (Eigen::Index r = 0; r < xz.rows(); ++r) {
    float gx = 0, gz = 0;
    const float d = field.sample(xz(r, 0), xz(r, 1), gx, gz);
    if (!(d < margin)) continue;
    const float norm = std::sqrt(gx * gx + gz * gz);
    if (!(norm > 1e-6f)) continue;
    const float step = (margin - d) / norm;
    delta(r, 0) = step * gx;
    delta(r, 1) = step * gz;
  }
}

}  // namespace unihm
