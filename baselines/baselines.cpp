// The adapters' shared entry point (see baselines/*.hpp); keeps the library non-empty.
namespace unihm::baselines {}
