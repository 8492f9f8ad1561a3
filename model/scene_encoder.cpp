// Voxel ViT-VAE scene encoder (see scene_encoder.hpp).
#include "model/scene_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace unihm {

namespace {

std::int64_t ceil_div(std::int64_t a, std::int64_t b) { return (a + b - 1) / b; }

[[noreturn]] void bad_config(const WeightReader& w, const std::string& key, const std::string& problem) {
  throw WeightFileError(w.file().path(), "", "metadata '" + key + "' " + problem);
}

// Pooled values of one pooled row (px, py, all pz) into `line` (tz * patch cells), padding included.
void pool_line(const VoxelGridView& g, int pool, int pad_value, std::int64_t px, std::int64_t py,
               std::vector<std::uint8_t>& line) {
  std::fill(line.begin(), line.end(), std::uint8_t{0});
  const std::int64_t x0 = px * pool, y0 = py * pool;
  const std::int64_t x1 = std::min(g.nx, x0 + pool), y1 = std::min(g.ny, y0 + pool);
  for (std::int64_t rx = x0; rx < x1; ++rx)
    for (std::int64_t ry = y0; ry < y1; ++ry) {
      const std::uint8_t* raw = g.data + (rx * g.ny + ry) * g.nz;
      for (std::size_t pz = 0; pz < line.size(); ++pz) {
        const std::int64_t z0 = static_cast<std::int64_t>(pz) * pool, z1 = std::min(g.nz, z0 + pool);
        std::uint8_t v = line[pz];
        for (std::int64_t rz = z0; rz < z1 && !v; ++rz) v = raw[rz] != 0;
        line[pz] = v;
      }
    }
  if (!pad_value) return;
  const bool pad_xy = x0 + pool > g.nx || y0 + pool > g.ny;  // the cell reaches past the grid
  for (std::size_t pz = 0; pz < line.size(); ++pz)
    if (pad_xy || static_cast<std::int64_t>(pz + 1) * pool > g.nz) line[pz] = 1;
}

}  // namespace

RowMatrixF voxel_patches(const VoxelGridView& g, int pool, int patch, int pad_value) {
  if (!g.data || g.nx <= 0 || g.ny <= 0 || g.nz <= 0)
    throw std::invalid_argument("SceneEncoder: the occupancy grid is empty");
  if (pool < 1 || patch < 1) throw std::invalid_argument("SceneEncoder: pool and patch must be >= 1");
  const std::int64_t cell = static_cast<std::int64_t>(pool) * patch;
  const std::int64_t tx = ceil_div(g.nx, cell), ty = ceil_div(g.ny, cell), tz = ceil_div(g.nz, cell);
  const std::int64_t p = patch;
  RowMatrixF out(tx * ty * tz, p * p * p);
  // Each pooled x index px owns the columns with dx = px % patch: no two iterations write one cell.
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t px = 0; px < tx * p; ++px) {
    std::vector<std::uint8_t> line(static_cast<std::size_t>(tz * p));
    for (std::int64_t py = 0; py < ty * p; ++py) {
      pool_line(g, pool, pad_value, px, py, line);
      const std::int64_t token_xy = (px / p * ty + py / p) * tz, col_xy = ((px % p) * p + py % p) * p;
      for (std::int64_t pz = 0; pz < tz * p; ++pz)
        out(token_xy + pz / p, col_xy + pz % p) = line[static_cast<std::size_t>(pz)];
    }
  }
  return out;
}

RowMatrixF sincos3d_position_embedding(int tx, int ty, int tz, int width) {
  const int d = 2 * (width / 6), half = d / 2;
  RowMatrixF pe = RowMatrixF::Zero(static_cast<Eigen::Index>(tx) * ty * tz, width);
  const int counts[3] = {tx, ty, tz};
  for (Eigen::Index t = 0; t < pe.rows(); ++t) {
    const int index[3] = {static_cast<int>(t / (ty * tz)), static_cast<int>(t / tz % ty), static_cast<int>(t % tz)};
    for (int a = 0; a < 3; ++a) {
      const double pos = index[a] + 0.5 - counts[a] / 2.0;  // from the grid centre, in patches
      for (int k = 0; k < half; ++k) {
        const double angle = pos * std::pow(10000.0, -static_cast<double>(k) / half);
        pe(t, a * d + k) = static_cast<float>(std::sin(angle));
        pe(t, a * d + half + k) = static_cast<float>(std::cos(angle));
      }
    }
  }
  return pe;
}

SceneEncoder::SceneEncoder(const WeightReader& w) {
  SceneEncoderConfig& c = config_;
  c.layers = w.meta_int("scene.layers");
  c.heads = w.meta_int("scene.heads");
  c.width = w.meta_int("scene.width");
  c.ffn = w.meta_int("scene.ffn");
  c.latent = w.meta_int("scene.latent");
  c.pool = w.meta_int("scene.pool");
  c.patch = w.meta_int("scene.patch");
  c.pad_value = w.meta_int("scene.pad_value", 1);
  c.ln_eps = w.meta_float("scene.ln_eps", 1e-5f);
  if (c.layers < 0) bad_config(w, "scene.layers", "must be >= 0");
  if (c.width < 6) bad_config(w, "scene.width", "must be >= 6 (3-D sin-cos position embedding)");
  if (c.pool < 1) bad_config(w, "scene.pool", "must be >= 1");
  if (c.patch < 1) bad_config(w, "scene.patch", "must be >= 1");
  if (c.pad_value != 0 && c.pad_value != 1) bad_config(w, "scene.pad_value", "must be 0 or 1");
  const std::string pos = w.meta_string("scene.pos_embedding", "sincos3d");
  if (pos != "sincos3d") bad_config(w, "scene.pos_embedding", "= '" + pos + "' is not supported (sincos3d)");

  patch_embed_ = w.linear("patch_embed", c.patch * c.patch * c.patch, c.width);
  const std::vector<float> cls = w.values("cls_token", {1, 1, c.width});
  cls_token_ = Eigen::Map<const Eigen::RowVectorXf>(cls.data(), c.width);
  for (int i = 0; i < c.layers; ++i) {
    const WeightReader b = w.child("blocks").child(std::to_string(i));
    blocks_.push_back({b.layer_norm("ln_1", c.width, c.ln_eps), b.layer_norm("ln_2", c.width, c.ln_eps),
                       b.attention("attn", c.width, c.heads), b.linear("mlp.fc1", c.width, c.ffn),
                       b.linear("mlp.fc2", c.ffn, c.width)});
  }
  ln_final_ = w.layer_norm("ln_final", c.width, c.ln_eps);
  head_ = w.linear("head", c.width, 2 * c.latent);
}

SceneEncoder SceneEncoder::load(const std::string& path) {
  const SafetensorsFile file = SafetensorsFile::open(path);
  return SceneEncoder(WeightReader(file, "scene."));
}

void SceneEncoder::encode_moments(const VoxelGridView& grid, Eigen::RowVectorXf& mean,
                                  Eigen::RowVectorXf& logvar) const {
  const SceneEncoderConfig& c = config_;
  const RowMatrixF patches = voxel_patches(grid, c.pool, c.patch, c.pad_value);
  const std::int64_t cell = static_cast<std::int64_t>(c.pool) * c.patch;
  RowMatrixF x(patches.rows() + 1, c.width);
  x.row(0) = cls_token_;
  x.bottomRows(patches.rows()) =
      patch_embed_(patches) + sincos3d_position_embedding(static_cast<int>((grid.nx + cell - 1) / cell),
                                                          static_cast<int>((grid.ny + cell - 1) / cell),
                                                          static_cast<int>((grid.nz + cell - 1) / cell), c.width);
  RowMatrixF h, f;
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    h = x;
    b.ln_1.apply(h);
    if (i + 1 == blocks_.size()) {
      // Only the cls token is read after the last block: attend from it alone, same result.
      RowMatrixF cls = x.topRows(1) + b.attn.cross_attention(h.topRows(1), h);
      x.swap(cls);  // (not x = x.topRows(1) + ...: the resize would free what it reads)
    } else {
      x += b.attn.self_attention(h, false);
    }
    h = x;
    b.ln_2.apply(h);
    b.fc1.forward(h, f);
    nn::gelu(f);
    x += b.fc2(f);
  }
  h = x.topRows(1);
  ln_final_.apply(h);
  const RowMatrixF out = head_(h);
  mean = out.leftCols(c.latent);
  logvar = out.rightCols(c.latent);
}

Eigen::RowVectorXf SceneEncoder::encode(const VoxelGridView& grid) const {
  Eigen::RowVectorXf mean, logvar;
  encode_moments(grid, mean, logvar);
  return mean;
}

}  // namespace unihm
