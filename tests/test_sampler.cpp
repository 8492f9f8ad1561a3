// [sampler]: DDIM schedule, the counter-based noise stream, thread-count independence of the backbone
// and denoiser, and the KV-cached backbone against a full causal recompute.
#include <catch2/catch.hpp>

#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "model/backbone.hpp"
#include "model/ddim.hpp"
#include "model/denoiser.hpp"
#include "model/few_rows_linear.hpp"
#include "model/safetensors.hpp"
#include "model/sampler_noise.hpp"
#include "model/weight_reader.hpp"

namespace fs = std::filesystem;
using namespace unihm;

namespace {

// Random tensors of the given shapes (normal, scale 0.2; LayerNorm weights near 1).
struct RandomWeights {
  std::mt19937 rng{1234};
  std::vector<TensorToWrite> tensors;
  void add(const std::string& name, std::vector<std::int64_t> shape, float scale = 0.2f, float offset = 0.0f) {
    std::int64_t n = 1;
    for (auto s : shape) n *= s;
    std::normal_distribution<float> normal(0.0f, 1.0f);
    std::vector<float> v(static_cast<std::size_t>(n));
    for (auto& x : v) x = offset + scale * normal(rng);
    tensors.push_back({name, std::move(shape), std::move(v)});
  }
  void linear(const std::string& name, std::int64_t in, std::int64_t out) {
    add(name + ".weight", {out, in}, 1.0f / std::sqrt(static_cast<float>(in)));
    add(name + ".bias", {out}, 0.1f);
  }
  void norm(const std::string& name, std::int64_t d) {
    add(name + ".weight", {d}, 0.2f, 1.0f);
    add(name + ".bias", {d}, 0.1f);
  }
  void attention(const std::string& name, std::int64_t w) {
    add(name + ".in_proj_weight", {3 * w, w}, 1.0f / std::sqrt(static_cast<float>(w)));
    add(name + ".in_proj_bias", {3 * w}, 0.1f);
    linear(name + ".out_proj", w, w);
  }
};

constexpr int kW = 32, kHeads = 4, kFfn = 64, kLayers = 2, kCodes = 16, kDof = 6, kText = 24, kMaxLen = 20;

std::string small_weight_file() {
  RandomWeights r;
  r.add("backbone.token_embedding.weight", {kCodes + 1, kW}, 1.0f);
  r.add("backbone.pos_embedding", {kMaxLen, kW}, 0.3f);
  r.add("backbone.null_text", {kW}, 0.3f);
  r.linear("backbone.text_proj", kText, kW);
  r.linear("backbone.traj_proj", kDof, kW);
  r.attention("backbone.fusion", kW);
  for (int i = 0; i < kLayers; ++i) {
    const std::string b = "backbone.blocks." + std::to_string(i);
    r.norm(b + ".ln1", kW);
    r.attention(b + ".attn", kW);
    r.norm(b + ".ln2", kW);
    r.linear(b + ".fc1", kW, kFfn);
    r.linear(b + ".fc2", kFfn, kW);
  }
  r.norm("backbone.ln_final", kW);
  r.linear("backbone.token_head", kW, kCodes);
  r.linear("backbone.cme_head", kW, kW);
  const int dw = 40, chunk = 8 * kDof;
  r.linear("denoiser.in_proj", chunk, dw);
  r.linear("denoiser.cond_proj", kW, dw);
  r.linear("denoiser.time_fc1", 16, dw);
  r.linear("denoiser.time_fc2", dw, dw);
  for (int i = 0; i < 2; ++i) {
    const std::string b = "denoiser.blocks." + std::to_string(i);
    r.norm(b + ".ln", dw);
    r.linear(b + ".fc1", dw, dw);
    r.linear(b + ".fc2", dw, dw);
  }
  r.norm("denoiser.ln_out", dw);
  r.linear("denoiser.out_proj", dw, chunk);
  r.add("denoiser.traj_mean", {kDof}, 0.3f);
  r.add("denoiser.traj_std", {kDof}, 0.1f, 1.0f);
  const fs::path dir = fs::temp_directory_path() / ("unihm_test_sampler_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "small.safetensors").string();
  save_safetensors(path, r.tensors,
                   {{"backbone.layers", std::to_string(kLayers)}, {"backbone.heads", std::to_string(kHeads)},
                    {"backbone.width", std::to_string(kW)}, {"backbone.ffn", std::to_string(kFfn)},
                    {"backbone.max_len", std::to_string(kMaxLen)}, {"denoiser.dof", std::to_string(kDof)},
                    {"denoiser.width", std::to_string(dw)}, {"denoiser.blocks", "2"}, {"denoiser.time_dim", "16"}});
  return path;
}

BackboneConfig dims() {
  BackboneConfig d;
  d.codes = kCodes;
  d.dof = kDof;
  d.text_dim = kText;
  return d;
}

RowMatrixF random_rows(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  RowMatrixF m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

}  // namespace

TEST_CASE("DDIM schedule: scaled-linear betas, 20 steps with offset 1, alpha 1 at the end", "[sampler]") {
  const DdimSchedule s;
  // Values from numpy: np.cumprod(1 - np.linspace(sqrt(0.00085), sqrt(0.012), 1000) ** 2).
  const auto& ab = s.alphas_cumprod();
  REQUIRE(ab.size() == 1000);
  CHECK(ab[0] == Approx(0.99915).epsilon(1e-14));
  CHECK(ab[1] == Approx(0.9982960278384514).epsilon(1e-13));
  CHECK(ab[500] == Approx(0.2763326838229746).epsilon(1e-12));
  CHECK(ab[999] == Approx(0.004660098513077238).epsilon(1e-11));
  const auto& st = s.steps();
  REQUIRE(st.size() == 20);
  for (int i = 0; i < 20; ++i) CHECK(st[static_cast<std::size_t>(i)].t == 951 - 50 * i);
  CHECK(st[0].alpha_bar == Approx(0.0081550045674304).epsilon(1e-11));
  CHECK(st[0].alpha_bar_prev == Approx(0.014004897893943923).epsilon(1e-11));
  CHECK(st.back().t == 1);
  CHECK(st.back().alpha_bar_prev == 1.0);
  CHECK(st.back().x0_coef == 1.0f);
  CHECK(st.back().xt_coef == 0.0f);
  // With the true x0, a step lands on sqrt(ab_prev) x0 + sqrt(1 - ab_prev) eps (the DDIM eta = 0 update).
  for (const DdimStep& d : st) {
    const double x0 = 0.7, eps = -1.3;
    const double xt = std::sqrt(d.alpha_bar) * x0 + std::sqrt(1 - d.alpha_bar) * eps;
    const double prev = d.x0_coef * x0 + d.xt_coef * xt;
    CHECK(prev == Approx(std::sqrt(d.alpha_bar_prev) * x0 + std::sqrt(1 - d.alpha_bar_prev) * eps).margin(1e-6));
  }
  CHECK_THROWS_AS(DdimSchedule(DdimConfig{1000, 20, 50}), std::invalid_argument);
  CHECK_THROWS_AS(DdimSchedule(DdimConfig{1000, 0, 1}), std::invalid_argument);
}

TEST_CASE("Noise stream: splitmix64 reference values, Gaussian moments, keyed and order-free", "[sampler]") {
  // The published splitmix64 sequence from state 0 (state += golden gamma, then the mix).
  CHECK(splitmix64(0) == 0xE220A8397B1DCDAFull);
  CHECK(splitmix64(0x9E3779B97F4A7C15ull) == 0x6E789E6AA1B965F4ull);
  CHECK(splitmix64(2 * 0x9E3779B97F4A7C15ull) == 0x06C45D188009454Full);

  const NoiseStream a(7, 0, NoisePurpose::kChunkNoise, 3);
  std::vector<float> z(200001);
  a.gaussian(z.data(), static_cast<int>(z.size()));
  double sum = 0, sq = 0, quart = 0;
  for (float v : z) sum += v, sq += double(v) * v, quart += double(v) * v * v * v;
  const double n = static_cast<double>(z.size());
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(sq / n == Approx(1.0).margin(0.015));
  CHECK(quart / n == Approx(3.0).margin(0.1));
  // A prefix is the same draws (counter-based), another index / seed / sample gives other draws.
  std::vector<float> head(11);
  a.gaussian(head.data(), 11);
  for (int i = 0; i < 11; ++i) CHECK(head[static_cast<std::size_t>(i)] == z[static_cast<std::size_t>(i)]);
  std::vector<float> other(11);
  NoiseStream(7, 0, NoisePurpose::kChunkNoise, 4).gaussian(other.data(), 11);
  CHECK(other != head);
  NoiseStream(7, 1, NoisePurpose::kChunkNoise, 3).gaussian(other.data(), 11);
  CHECK(other != head);
  NoiseStream(8, 0, NoisePurpose::kChunkNoise, 3).gaussian(other.data(), 11);
  CHECK(other != head);
  for (std::uint64_t c = 0; c < 1000; ++c) {
    const double u = a.uniform(c);
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
  }
}

TEST_CASE("Backbone: KV-cached steps equal a full causal recompute, per batch row", "[sampler]") {
  const std::string path = small_weight_file();
  const SafetensorsFile f = SafetensorsFile::open(path);
  const Backbone bb = Backbone::load(WeightReader(f, "backbone."), dims());
  const int len = 9;
  const RowMatrixF seq0 = random_rows(len, kW, 1), seq1 = random_rows(len, kW, 2);
  const RowMatrixF full0 = bb.forward_full(seq0), full1 = bb.forward_full(seq1);
  BackboneState state = bb.start(2);
  int at = 0;
  double worst = 0;
  for (int n : {3, 1, 1, 2, 1, 1}) {
    RowMatrixF x(2 * n, kW), hidden;
    x.topRows(n) = seq0.middleRows(at, n);
    x.bottomRows(n) = seq1.middleRows(at, n);
    bb.forward(x, state, hidden);
    worst = std::max(worst, static_cast<double>((hidden.topRows(n) - full0.middleRows(at, n)).cwiseAbs().maxCoeff()));
    worst = std::max(worst, static_cast<double>((hidden.bottomRows(n) - full1.middleRows(at, n)).cwiseAbs().maxCoeff()));
    at += n;
  }
  REQUIRE(at == len);
  CHECK(state.length == len);
  CHECK(worst < 1e-5);
  // The two rows really differ (the batch does not mix rows).
  CHECK((full0 - full1).cwiseAbs().maxCoeff() > 0.1);
  // Capacity is checked.
  RowMatrixF too_long = random_rows(2 * (kMaxLen - len + 1), kW, 3), hidden;
  CHECK_THROWS_AS(bb.forward(too_long, state, hidden), std::invalid_argument);
}

TEST_CASE("Backbone and denoiser are bit-identical with 1 and 2 OpenMP threads", "[sampler]") {
  const std::string path = small_weight_file();
  const SafetensorsFile f = SafetensorsFile::open(path);
  const Backbone bb = Backbone::load(WeightReader(f, "backbone."), dims());
  const Denoiser dn = Denoiser::load(WeightReader(f, "denoiser."), kW);
  CHECK(dn.config().chunk() == 8 * kDof);
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    BackboneState s = bb.start(2);
    RowMatrixF hidden, cme, logits, cond, x0;
    const RowMatrixF chunk = random_rows(8, kDof, 5);
    RowMatrixF x(2, kW);
    x.row(0) = bb.step_input(3, chunk);
    x.row(1) = bb.step_input(kCodes, chunk);
    bb.forward(random_rows(4, kW, 4), s, hidden);
    bb.forward(x, s, hidden);
    bb.cme(hidden, cme);
    bb.token_logits(hidden, logits);
    DenoiserWork work;
    dn.condition(cme, cond);
    dn.predict(random_rows(1, 8 * kDof, 6), cond, dn.time_embedding(951), x0, work,
               Eigen::RowVectorXf::Zero(8 * kDof));
    RowMatrixF all(1, cme.size() + logits.size() + x0.size());
    all << cme.reshaped<Eigen::RowMajor>().transpose(), logits.reshaped<Eigen::RowMajor>().transpose(),
        x0.reshaped<Eigen::RowMajor>().transpose();
    return all;
  };
  const int before = omp_get_max_threads();
  const RowMatrixF one = run(1), two = run(2);
  omp_set_num_threads(before);
  CHECK((one.array() == two.array()).all());
  CHECK(one.allFinite());
}

TEST_CASE("few_rows_forward equals Linear::forward and is thread-count independent", "[sampler]") {
  nn::Linear l;
  l.weight = random_rows(1000, 1024, 11);  // big enough for the parallel path, a ragged last block
  l.bias = random_rows(1, 1000, 12).row(0);
  for (int rows : {1, 2, 4, 5}) {
    const RowMatrixF x = random_rows(rows, 1024, 13);
    RowMatrixF ref, one, two;
    l.forward(x, ref);
    omp_set_num_threads(1);
    few_rows_forward(l, x, one);
    omp_set_num_threads(2);
    few_rows_forward(l, x, two);
    CHECK((one.array() == two.array()).all());
    CHECK((one - ref).cwiseAbs().maxCoeff() < 1e-4);
  }
  RowMatrixF y;
  CHECK_THROWS_AS(few_rows_forward(l, random_rows(2, 511, 1), y), std::invalid_argument);
}

TEST_CASE("Denoiser: sinusoidal embedding and shape checks", "[sampler]") {
  const Eigen::RowVectorXf e = sinusoidal_embedding(951.0, 8);
  // f_i = 10000^(-i/4): i = 0 -> 1, i = 2 -> 0.01
  CHECK(e[0] == Approx(std::sin(951.0)).margin(1e-6));
  CHECK(e[4] == Approx(std::cos(951.0)).margin(1e-6));
  CHECK(e[2] == Approx(std::sin(9.51)).margin(1e-6));
  CHECK(e[7] == Approx(std::cos(951.0 * std::pow(10000.0, -0.75))).margin(1e-6));
  CHECK_THROWS_AS(sinusoidal_embedding(1.0, 7), std::invalid_argument);
  const std::string path = small_weight_file();
  const SafetensorsFile f = SafetensorsFile::open(path);
  const Denoiser dn = Denoiser::load(WeightReader(f, "denoiser."), kW);
  RowMatrixF x0, cond = random_rows(2, dn.config().width, 7);
  DenoiserWork work;
  CHECK_THROWS_AS(dn.predict(random_rows(3, 8 * kDof, 1), cond, dn.time_embedding(1), x0, work,
                             Eigen::RowVectorXf::Zero(8 * kDof)),
                  std::invalid_argument);
  // A wrongly shaped tensor names the file and the tensor.
  CHECK_THROWS_WITH(Denoiser::load(WeightReader(f, "denoiser."), kW + 1), Catch::Contains("denoiser.cond_proj.weight"));
}
