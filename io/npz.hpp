#pragma once
// numpy .npz archives (zip of .npy members, stored or deflated) through libzip.
#include <map>
#include <string>

#include "io/npy.hpp"

namespace unihm {

using NpzArchive = std::map<std::string, NpyArray>;  // key without the ".npy" suffix

// Throws InputError (file named; key named when a member is bad) on a missing, truncated or
// non-zip file, or on a member that is not a valid .npy.
NpzArchive load_npz(const std::string& path);
// Deflated by default, as np.savez_compressed. Written to a temporary file and renamed.
void save_npz(const std::string& path, const NpzArchive& arrays, bool compress = true);

}  // namespace unihm
