#pragma once
// Each bind_*.cpp adds one room's names to the module; module.cpp calls them in floor order.
#include <pybind11/pybind11.h>

namespace unihm::bindings {

void bind_metrics(pybind11::module_& m);   // bind_metrics.cpp
void bind_io(pybind11::module_& m);        // bind_io.cpp
void bind_features(pybind11::module_& m);  // bind_features.cpp
void bind_humanml3d(pybind11::module_& m);  // bind_humanml3d.cpp
void bind_evaluator(pybind11::module_& m);  // bind_evaluator.cpp
void bind_text(pybind11::module_& m);      // bind_text.cpp
void bind_protocol(pybind11::module_& m);  // bind_protocol.cpp
void bind_reports(pybind11::module_& m);   // bind_reports.cpp
void bind_history(pybind11::module_& m);   // bind_history.cpp
void bind_baselines(pybind11::module_& m); // bind_baselines.cpp

}  // namespace unihm::bindings
