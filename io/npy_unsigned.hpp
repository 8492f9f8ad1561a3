#pragma once
// Readers for the unsigned-integer arrays numpy users hand us: SMPL-X model files store faces and
// kintree_table as uint32, voxel grids are often uint8. The evaluator's .npy parser accepts signed
// types only, so the dtype is reinterpreted as the same-width signed (or bool, for one byte) type:
// '|u1' -> '|b1' (raw bytes kept, nonzero = true), '<u4' -> '<i4', '<u8' -> '<i8'. Values at or above
// 2^31 (2^63) wrap, which maps SMPL's 2^32-1 root parent to -1 and leaves every index in range intact.
#include <map>
#include <string>
#include <vector>

#include "io/npy.hpp"

namespace unihm {

NpyArray load_npy_unsigned_ok(const std::string& path);

// The named members of an .npz (others, such as SMPL-X's pickled dicts, are never parsed). Missing
// members are absent from the result; a member that cannot be parsed throws InputError (file, key).
std::map<std::string, NpyArray> load_npz_members(const std::string& path, const std::vector<std::string>& keys);

}  // namespace unihm
