// Occupancy grid files: .npy voxels plus a known or sidecar-given extent.
#include "io/scene_grid_io.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "io/input_error.hpp"
#include "io/input_limits.hpp"
#include "io/json_text.hpp"
#include "io/npy_unsigned.hpp"

namespace unihm {
namespace {

struct KnownExtent {
  const char* name;
  std::array<std::int64_t, 3> dims;
  Eigen::Vector3f min;
};

// docs/protocol.md 4: 2 cm voxels.
const KnownExtent kKnown[] = {
    {"TRUMANS training", {300, 100, 400}, Eigen::Vector3f(-3, 0, -4)},
    {"LINGO test", {400, 100, 600}, Eigen::Vector3f(-4, 0, -6)},
};
constexpr float kVoxel = 0.02f;

std::string sidecar_path(const std::string& path) {
  return std::filesystem::path(path).replace_extension(".json").string();
}

// A JSON number as float; one beyond float's range is refused (the narrowing cast would be undefined).
float finite_float(const nlohmann::json& j, const std::string& file, const char* key) {
  const double v = j.get<double>();
  if (!(std::fabs(v) <= std::numeric_limits<float>::max())) throw InputError(file, key, "must be finite");
  return static_cast<float>(v);
}

Eigen::Vector3f vec3(const nlohmann::json& j, const std::string& file, const char* key) {
  if (!j.is_array() || j.size() != 3) throw InputError(file, key, "must be a list of 3 numbers [x, y, z]");
  Eigen::Vector3f v;
  for (int a = 0; a < 3; ++a) {
    if (!j[a].is_number()) throw InputError(file, key, "must be a list of 3 numbers [x, y, z]");
    v[a] = finite_float(j[a], file, key);
  }
  if (!v.allFinite()) throw InputError(file, key, "must be finite");
  return v;
}

// The sidecar sets min and voxel_size; an optional "max" must agree with min + dims * voxel_size.
void apply_sidecar(const std::string& file, OccupancyGrid& grid) {
  const nlohmann::json j = parse_json_text(read_input_file(file), file);
  if (!j.is_object() || !j.contains("min") || !j.contains("voxel_size"))
    throw InputError(file, "", R"(must be an object {"min": [x, y, z], "voxel_size": s})");
  grid.min_corner = vec3(j["min"], file, "min");
  if (!j["voxel_size"].is_number() || !(finite_float(j["voxel_size"], file, "voxel_size") > 0))
    throw InputError(file, "voxel_size", "must be a positive number");
  grid.voxel_size = finite_float(j["voxel_size"], file, "voxel_size");
  if (j.contains("max")) {
    const Eigen::Vector3f max = vec3(j["max"], file, "max");
    if ((max - grid.max_corner()).cwiseAbs().maxCoeff() > 1e-4f)
      throw InputError(file, "max",
                       fmt::format("[{}, {}, {}] does not match min + shape * voxel_size = [{}, {}, {}]", max.x(),
                                   max.y(), max.z(), grid.max_corner().x(), grid.max_corner().y(), grid.max_corner().z()));
  }
}

}  // namespace

OccupancyGrid load_occupancy_grid(const std::string& path) {
  const NpyArray a = load_npy_unsigned_ok(path);  // uint8 arrives as bool with its raw bytes
  if (a.dtype != DType::boolean)
    throw InputError(path, "", fmt::format("dtype {}: an occupancy grid must be bool or uint8", a.dtype_name()));
  if (a.shape.size() != 3)
    throw InputError(path, "", fmt::format("must be 3-D (nx, ny, nz), got {} dimensions", a.shape.size()));
  OccupancyGrid grid;
  for (int k = 0; k < 3; ++k) grid.dims[k] = a.shape[k];
  grid.data = a.data;
  grid.voxel_size = kVoxel;
  const std::string sidecar = sidecar_path(path);
  std::error_code ec;
  if (std::filesystem::exists(sidecar, ec)) {
    apply_sidecar(sidecar, grid);
  } else {
    const KnownExtent* known = nullptr;
    for (const auto& k : kKnown)
      if (k.dims == grid.dims) known = &k;
    if (known == nullptr)
      throw InputError(path, "",
                       fmt::format("shape ({}, {}, {}) is neither TRUMANS training (300, 100, 400) nor LINGO test "
                                   "(400, 100, 600): write {} with {{\"min\": [x, y, z], \"voxel_size\": s}}",
                                   grid.dims[0], grid.dims[1], grid.dims[2], sidecar));
    grid.min_corner = known->min;
  }
  try {
    grid.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(path, "", e.what());
  }
  return grid;
}

}  // namespace unihm
