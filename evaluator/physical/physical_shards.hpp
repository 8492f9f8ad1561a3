#pragma once
// Physical metrics across shards. `score --shard i/n` computes the per-motion physical values of the
// items it owns in every row (compute_physical_rows with the shard) and stores them in its shard
// file; `merge` concatenates them in shard order and bootstraps them as one run does, so the merged
// values are the single run's, bit for bit (the bootstrap only sees per-motion values, in order).
// Shard keys: physical_rows int64 (1,); physical_r{k}_names unicode (M,); physical_r{k}_values
// float64 (items, M), NaN where a motion lacks a metric; physical_warnings unicode (W,);
// physical_options unicode (1,), physical_options_fingerprint of the options used.
#include <optional>
#include <string>
#include <vector>

#include "io/npz.hpp"
#include "evaluator/physical/physical_scoring.hpp"
#include "evaluator/shards.hpp"

namespace unihm {

// What shards and merge must agree on: every option that changes a value. Folders are left out
// (each machine may keep the meshes elsewhere); whether a body model is used is in.
std::string physical_options_fingerprint(const PhysicalOptions& options);

void add_physical_shard(NpzArchive& shard, const PhysicalRows& rows, const PhysicalOptions& options);

// The rows of all shards, concatenated in shard order. InputError (the shard file named) when a shard
// has no physical part (made with --no-physical, or by an older version), when its options differ
// from `options`, or when its arrays are malformed.
PhysicalRows physical_rows_from_shards(const std::vector<ShardFile>& shards, const PhysicalOptions& options);

}  // namespace unihm
