// Training data for the built-in sampler: unihm_eval.make_synthetic_smpl_set /
// synthetic_rest_joints (evaluator/synthetic/smpl_params.hpp).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings/bindings.hpp"
#include "bindings/motion_set_convert.hpp"
#include "evaluator/synthetic/smpl_params.hpp"

namespace py = pybind11;

namespace unihm::bindings {
namespace {

py::array_t<float> rest_joints_array(double scale) {
  const auto rest = synthetic_rest_joints(scale);
  py::array_t<float> out({22, 3});
  std::copy(rest.begin(), rest.end(), out.mutable_data());
  return out;
}

py::dict smpl_benchmark(std::int64_t train_motions, std::int64_t test_motions, std::uint64_t seed) {
  SyntheticOptions o;
  o.train_motions = train_motions;
  o.test_motions = test_motions;
  o.seed = seed;
  SyntheticSmplSets b;
  {
    py::gil_scoped_release release;
    b = make_synthetic_smpl_set(o);
  }
  py::dict out;
  out["train"] = motion_set_to_dict(std::move(b.sets.train));
  out["test"] = motion_set_to_dict(std::move(b.sets.test));
  out["train_family"] = b.sets.train_family;
  out["test_family"] = b.sets.test_family;
  out["train_scale"] = py::array_t<double>(b.train_scale.size(), b.train_scale.data());
  out["test_scale"] = py::array_t<double>(b.test_scale.size(), b.test_scale.data());
  out["rest_joints"] = rest_joints_array(1.0);
  return out;
}

}  // namespace

void bind_synthetic_training(py::module_& m) {
  m.def("make_synthetic_smpl_set", &smpl_benchmark, py::arg("train_motions") = 2048,
        py::arg("test_motions") = 1024, py::arg("seed") = 2024,
        R"doc(The embedded synthetic benchmark with SMPL parameters: make_synthetic_benchmark's dict (same
motions, joints bit for bit) whose sets also hold root_trans (N,T,3), root_orient (N,T,3) and body_pose
(N,T,63) axis-angle, plus train_scale / test_scale (N,) body scales and rest_joints (22, 3), the
scale-1 rest skeleton (sampler.rest_joints). FK with synthetic_rest_joints(scale) reproduces a motion's
joints; with rest_joints (scale 1) only up to bone length.)doc");
  m.def("synthetic_rest_joints", &rest_joints_array, py::arg("scale") = 1.0,
        "Rest joints (22, 3) of the synthetic body at `scale` (metres, y-up, feet on the floor).");
}

}  // namespace unihm::bindings
