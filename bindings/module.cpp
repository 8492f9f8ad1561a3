// The Python module unihm_eval: numpy in and out, the same names as the C++ core.
#include "bindings/bindings.hpp"
#include "bindings/module_overview.hpp"

PYBIND11_MODULE(unihm_eval, m) {
  m.doc() = unihm::bindings::kModuleOverview;
  m.attr("builtin_sampler_weights") = UNIHM_EMBEDDED_SAMPLER;
  m.attr("__version__") = UNIHM_VERSION;
  unihm::bindings::bind_metrics(m);
  unihm::bindings::bind_io(m);
  unihm::bindings::bind_features(m);
  unihm::bindings::bind_humanml3d(m);
  unihm::bindings::bind_evaluator(m);
  unihm::bindings::bind_text(m);
  unihm::bindings::bind_protocol(m);
  unihm::bindings::bind_evaluator_api(m);
  unihm::bindings::bind_reports(m);
  unihm::bindings::bind_history(m);
  unihm::bindings::bind_baselines(m);
  unihm::bindings::bind_geometry(m);
  unihm::bindings::bind_physical(m);
  unihm::bindings::bind_lfq_vae(m);
  unihm::bindings::bind_text_encoders(m);
  unihm::bindings::bind_scene_object_encoders(m);
  unihm::bindings::bind_sampler(m);
  unihm::bindings::bind_synthetic_training(m);
}
