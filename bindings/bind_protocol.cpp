// Placeholder until this room's bindings land.
#include "bindings/bindings.hpp"

namespace unihm::bindings {
void bind_protocol(pybind11::module_& m) {}
}  // namespace unihm::bindings
