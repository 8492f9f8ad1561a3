// The machine's single-precision GEMM rate through Eigen (the kernel the evaluator networks use),
// so their throughput can be quoted as a fraction of it.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

namespace {

void BM_EigenSgemm(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(n, n), b = Eigen::MatrixXf::Random(n, n);
  Eigen::MatrixXf c(n, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["FLOPS"] =
      benchmark::Counter(2.0 * n * n * n, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_EigenSgemm)->Arg(1024)->Unit(benchmark::kMillisecond);

}  // namespace
