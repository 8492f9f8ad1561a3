#pragma once
// The UniHM object encoder: PointNet++ single-scale grouping (Qi et al. 2017) over a point cloud of
// the object in its rest frame, in metres (docs/protocol.md 6: "PointNet++ over 1024 sampled points").
//
//   SA1  FPS npoint1 centroids; ball query (radius1, nsample1); per group [p - c] (3)
//        -> shared MLP (Linear + BatchNorm + ReLU per layer) -> max over the group
//   SA2  FPS npoint2 of the SA1 centroids; ball query over them (radius2, nsample2);
//        [p - c, f] (3 + C1) -> shared MLP -> max
//   SA3  group all: [c, f] (absolute xyz, 3 + C2) -> shared MLP -> max over the npoint2 rows
//   head Linear(C3 -> object.dim): the object latent the backbone reads.
// Paper-size defaults: 512 / 0.2 m / 32, 64-64-128; 128 / 0.4 m / 64, 128-128-256; 512-1024; dim 512.
//
// Weights: prefix "object.", names of the PyTorch twin (model/reference/pointnet2.py):
//   sa{1,2,3}.mlp.{j}.linear.weight (out, in) [.bias], sa{k}.mlp.{j}.bn.{weight,bias,running_mean,
//   running_var}, head.weight / head.bias. BatchNorm is eval-mode and folded into the Linear at load.
// Metadata: object.num_points, object.sa{1,2}.{npoint,radius,nsample}, object.sa{1,2,3}.mlp ("64,64,128"),
//   object.dim, object.bn_eps (1e-5). Deterministic: bit-identical whatever the OpenMP thread count.
#include <string>
#include <vector>

#include "model/layers.hpp"
#include "model/weight_reader.hpp"

namespace unihm {

struct SetAbstractionConfig {
  int npoint = 0;        // 0 for the global level
  float radius = 0.0f;   // metres
  int nsample = 0;
  std::vector<int> mlp;  // output widths of the shared MLP
};

struct ObjectEncoderConfig {
  int num_points = 1024;  // the nominal cloud size (callers sample this many; more or fewer also work)
  SetAbstractionConfig sa1, sa2, sa3;
  int dim = 512;
  float bn_eps = 1e-5f;
};

class ObjectEncoder {
 public:
  // Reads "object.*" tensors and metadata; throws WeightFileError naming the missing / mis-shaped key.
  explicit ObjectEncoder(const WeightReader& weights);
  static ObjectEncoder load(const std::string& path);

  const ObjectEncoderConfig& config() const { return config_; }
  int dim() const { return config_.dim; }

  // points (N, 3), N >= sa1.npoint, finite. Returns the latent (object.dim). Throws std::invalid_argument.
  Eigen::RowVectorXf encode(const Eigen::Ref<const RowMatrixF>& points) const;

 private:
  // One level's shared MLP: Linear with BatchNorm folded in; ReLU after every layer.
  struct SharedMlp {
    std::vector<nn::Linear> layers;
    void apply(RowMatrixF& x, RowMatrixF& scratch) const;  // x (rows, in) -> (rows, out), in place
  };
  // Local level: returns the new features (npoint, out) and fills new_xyz (npoint, 3).
  RowMatrixF set_abstraction(const SetAbstractionConfig& cfg, const SharedMlp& mlp,
                             const Eigen::Ref<const RowMatrixF>& xyz, const RowMatrixF* features,
                             RowMatrixF& new_xyz) const;

  ObjectEncoderConfig config_;
  SharedMlp sa1_, sa2_, sa3_;
  nn::Linear head_;
};

}  // namespace unihm
