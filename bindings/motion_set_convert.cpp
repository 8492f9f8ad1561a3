// MotionSet <-> dict of numpy arrays (see motion_set_convert.hpp).
#include "bindings/motion_set_convert.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

#include "io/input_error.hpp"

namespace py = pybind11;

namespace unihm::bindings {
namespace {

std::vector<py::ssize_t> dims_of(const std::vector<std::int64_t>& shape) {
  return std::vector<py::ssize_t>(shape.begin(), shape.end());
}

// A numpy array that owns `values` (moved to the heap, freed with the array).
template <typename T>
py::array_t<T> own(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(values));
  py::capsule free_it(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), heap->data(), free_it);
}

// numpy dtype to store `arr` as, or "" when the schema has no such type.
std::string target_dtype(const py::array& arr) {
  const py::dtype dt = arr.dtype();
  const char kind = dt.kind();
  const auto size = dt.itemsize();
  if (kind == 'f') return size == 8 || size > 8 ? "<f8" : "<f4";
  if (kind == 'i') return size == 4 ? "<i4" : "<i8";
  if (kind == 'u') return "<i8";
  if (kind == 'b') return "|b1";
  if (kind == 'U') return fmt::format("<U{}", std::max<py::ssize_t>(size / 4, 1));
  return "";
}

}  // namespace

py::array npy_to_numpy(NpyArray&& array) {
  auto* heap = new NpyArray(std::move(array));
  py::capsule free_it(heap, [](void* p) { delete static_cast<NpyArray*>(p); });
  return py::array(py::dtype(heap->dtype_name()), dims_of(heap->shape), heap->data.data(), free_it);
}

NpyArray numpy_to_npy(const py::handle& value, const std::string& label, const std::string& key) {
  py::module_ np = py::module_::import("numpy");
  py::array arr;
  try {
    arr = np.attr("asarray")(value);
  } catch (py::error_already_set& e) {
    throw InputError(label, key, fmt::format("cannot convert to a numpy array: {}", e.what()));
  }
  std::string target = target_dtype(arr);
  if (target.empty())
    throw InputError(label, key,
                     fmt::format("dtype '{}' is not supported (use float32/float64/int32/int64/"
                                 "bool/unicode str)",
                                 py::str(arr.dtype()).cast<std::string>()));
  arr = np.attr("ascontiguousarray")(arr, py::arg("dtype") = target);

  NpyArray out;
  std::vector<std::int64_t> shape(arr.shape(), arr.shape() + arr.ndim());
  if (target == "<f4")
    out.dtype = DType::float32;
  else if (target == "<f8")
    out.dtype = DType::float64;
  else if (target == "<i4")
    out.dtype = DType::int32;
  else if (target == "<i8")
    out.dtype = DType::int64;
  else if (target == "|b1")
    out.dtype = DType::boolean;
  else {
    out.dtype = DType::unicode;
    out.unicode_chars = static_cast<int>(arr.dtype().itemsize() / 4);
  }
  out.shape = std::move(shape);
  const std::size_t bytes = static_cast<std::size_t>(arr.nbytes());
  const auto* first = static_cast<const std::uint8_t*>(arr.data());
  out.data.assign(first, first + bytes);  // no zero-fill before the copy (a set's joints are hundreds of MB)
  // A zero-width unicode array ('<U0', e.g. np.array([''] * 0)): store as '<U1' of NULs.
  if (out.dtype == DType::unicode && out.unicode_chars == 0) {
    out.unicode_chars = 1;
    out.data.assign(static_cast<std::size_t>(out.size()) * 4, 0);
  }
  return out;
}

py::dict motion_set_to_dict(MotionSet&& set) {
  const std::int64_t n = set.num_motions, t = set.max_frames;
  py::dict d;
  d["joints"] = own(std::move(set.joints).to_vector(), {n, t, set.num_joints, 3});
  if (set.skeleton != "humanml3d") d["skeleton"] = py::str(set.skeleton);
  d["lengths"] = own(std::move(set.lengths), {n});
  d["fps"] = py::float_(set.fps);
  if (!set.texts.empty() && !set.texts[0].empty()) {
    std::vector<std::string> flat;
    for (auto& row : set.texts)
      for (auto& s : row) flat.push_back(std::move(s));
    std::vector<std::int64_t> shape =
        set.texts_flat ? std::vector<std::int64_t>{n}
                       : std::vector<std::int64_t>{n, static_cast<std::int64_t>(set.texts[0].size())};
    d["texts"] = npy_to_numpy(NpyArray::from_strings(shape, flat));
  }
  if (!set.group.empty()) d["group"] = own(std::move(set.group), {n});
  for (auto& [key, array] : set.extras) d[py::str(key)] = npy_to_numpy(std::move(array));
  return d;
}

py::dict motion_set_to_dict(const MotionSet& set) {
  return motion_set_to_dict(MotionSet(set));
}

namespace {
// Floating-point joints straight into float32 values: one copy (numpy_to_npy then the set's own
// conversion would be two). Anything else takes the generic path and its errors.
std::optional<Float32Joints> float32_joints(const py::handle& value, bool borrow) {
  py::module_ np = py::module_::import("numpy");
  py::array arr;
  try {
    arr = np.attr("asarray")(value);
  } catch (py::error_already_set&) {
    return std::nullopt;
  }
  if (arr.dtype().kind() != 'f' || arr.dtype().itemsize() > 8) return std::nullopt;
  arr = np.attr("ascontiguousarray")(arr, py::arg("dtype") = "<f4");  // float64: numpy's rounding cast
  Float32Joints out;
  out.shape.assign(arr.shape(), arr.shape() + arr.ndim());
  const auto* first = static_cast<const float*>(arr.data());
  const auto count = static_cast<std::size_t>(arr.size());
  const bool aligned = reinterpret_cast<std::uintptr_t>(first) % alignof(float) == 0;
  if (borrow && aligned) {
    // The set keeps a reference to the array; the last copy of the view drops it, under the GIL.
    PyObject* owner = arr.release().ptr();
    std::shared_ptr<const void> keep(owner, [](const void* o) {
      py::gil_scoped_acquire gil;
      Py_DECREF(static_cast<PyObject*>(const_cast<void*>(o)));
    });
    out.values = JointBuffer::borrow(first, count, std::move(keep));
    return out;
  }
  out.values.assign(first, first + count);
  return out;
}
}  // namespace

MotionSet motion_set_from_dict(const py::dict& arrays, const std::string& label, bool borrow) {
  NpzArchive archive;
  std::optional<Float32Joints> joints;
  for (auto item : arrays) {
    std::string key = py::str(item.first).cast<std::string>();
    if (item.second.is_none()) continue;
    if (key == "joints" && (joints = float32_joints(item.second, borrow))) continue;
    archive.emplace(key, numpy_to_npy(item.second, label, key));
  }
  if (joints) return motion_set_from_archive(archive, std::move(*joints), label);
  return motion_set_from_archive(archive, label);
}

}  // namespace unihm::bindings
