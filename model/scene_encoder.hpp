#pragma once
// The UniHM scene encoder: a ViT-VAE encoder over a boolean occupancy grid (docs/protocol.md 6: "ViT-VAE
// over the voxel grid (6 layers, 16 heads, width 1024, FFN 4096; latent 2 x 1024)"). The grid is
// encoded once per scene; the backbone reads the posterior MEAN.
//
//   grid (nx, ny, nz) C order, nonzero = occupied (TRUMANS (300,100,400), LINGO (400,100,600), 2 cm, y-up)
//   -> pad at the high end of every axis to a multiple of pool*patch with scene.pad_value (1: outside
//      the grid counts as occupied, as the TRUMANS / LINGO model code treats out-of-bounds lookups)
//   -> max-pool by scene.pool (5: 10 cm voxels)
//   -> cut into patch^3 cubes (patch 10: 1 m cubes, 6 x 2 x 8 = 96 tokens for TRUMANS, 192 for LINGO);
//      token order x-major then y then z, each cube flattened (dx, dy, dz) C order
//   -> patch_embed Linear(patch^3 -> width) + fixed 3-D sin-cos position embedding (below)
//   -> [cls_token; tokens] -> `layers` pre-LN blocks (x += attn(ln_1 x); x += fc2(GELU(fc1(ln_2 x))))
//   -> ln_final on the cls token -> head Linear(width -> 2 latent) = [mean, logvar].
// Position embedding "sincos3d": the patch centre per axis in patch units, measured from the grid
// centre (i + 0.5 - n / 2), so TRUMANS and LINGO grids (both centred on x = z = 0) give the same
// embedding at the same place. Each axis gets d = 2 floor(width / 6) columns (x first, then y, z;
// the remaining width % 6 columns are 0): [sin(pos w_k), cos(pos w_k)], w_k = 10000^(-k / (d/2)),
// k < d/2 (the MAE sin-cos embedding per axis). The cls token gets none. Any grid size works.
//
// Weights: prefix "scene.", PyTorch twin model/reference/scene_vit.py: patch_embed.{weight,bias},
// cls_token (1, 1, W), blocks.{i}.{ln_1, attn (nn.MultiheadAttention), ln_2, mlp.fc1, mlp.fc2},
// ln_final, head. Metadata: scene.layers, scene.heads, scene.width, scene.ffn, scene.latent,
// scene.pool, scene.patch (required), scene.pad_value (1), scene.ln_eps (1e-5),
// scene.pos_embedding ("sincos3d"). Deterministic whatever the OpenMP thread count.
#include <cstdint>
#include <string>
#include <vector>

#include "model/layers.hpp"
#include "model/weight_reader.hpp"

namespace unihm {

struct VoxelGridView {
  const std::uint8_t* data = nullptr;  // nx * ny * nz bytes, C order (x slowest), nonzero = occupied
  std::int64_t nx = 0, ny = 0, nz = 0;
};

struct SceneEncoderConfig {
  int layers = 6, heads = 16, width = 1024, ffn = 4096, latent = 1024;
  int pool = 5, patch = 10;
  int pad_value = 1;  // 0 or 1
  float ln_eps = 1e-5f;
};

// The pooled patches (tokens, patch^3) of a grid, float 0 / 1 (the patch-embedding input).
RowMatrixF voxel_patches(const VoxelGridView& grid, int pool, int patch, int pad_value);

// The fixed (tokens, width) position embedding of a (tx, ty, tz) patch grid (see above).
RowMatrixF sincos3d_position_embedding(int tx, int ty, int tz, int width);

class SceneEncoder {
 public:
  // Reads "scene.*"; throws WeightFileError naming the missing / mis-shaped tensor or metadata key.
  explicit SceneEncoder(const WeightReader& weights);
  static SceneEncoder load(const std::string& path);

  const SceneEncoderConfig& config() const { return config_; }
  int latent_dim() const { return config_.latent; }

  // The posterior mean (latent) of a grid; throws std::invalid_argument for an empty grid.
  Eigen::RowVectorXf encode(const VoxelGridView& grid) const;
  // Mean and log-variance (the head's two halves).
  void encode_moments(const VoxelGridView& grid, Eigen::RowVectorXf& mean, Eigen::RowVectorXf& logvar) const;

 private:
  struct Block {
    nn::LayerNorm ln_1, ln_2;
    nn::MultiHeadAttention attn;
    nn::Linear fc1, fc2;
  };
  SceneEncoderConfig config_;
  nn::Linear patch_embed_, head_;
  Eigen::RowVectorXf cls_token_;
  std::vector<Block> blocks_;
  nn::LayerNorm ln_final_;
};

}  // namespace unihm
