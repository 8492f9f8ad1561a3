// Placeholder until this room's bindings land.
#include "bindings/bindings.hpp"

namespace unihm::bindings {
void bind_reports(pybind11::module_&) {}
}  // namespace unihm::bindings
