#pragma once
// Scene occupancy grids on disk: <name>.npy, bool or uint8, shape (nx, ny, nz), array order
// [ix][iy][iz], y-up, 2 cm voxels (docs/protocol.md 4). Extent: a sidecar <name>.json
// {"min": [x, y, z], "voxel_size": s} if present; else the known TRUMANS training shape
// (300,100,400) over x [-3,3] y [0,2] z [-4,4] or the LINGO test shape (400,100,600) over
// [-4,4] x [0,2] x [-6,6].
#include <string>

#include "metrics/occupancy_grid.hpp"

namespace unihm {

// Throws InputError (file and key named): missing file, wrong dtype or rank, an unknown shape with no
// sidecar, a sidecar whose extent does not match the known shape it claims, bad JSON.
OccupancyGrid load_occupancy_grid(const std::string& path);

}  // namespace unihm
