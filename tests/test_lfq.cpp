// The LFQ quantiser (bit orders, index <-> code round trip, sign convention, bad input) and the C++ side
// of the LFQ-VAE (shapes, input checks, weight-file checks, thread determinism). Numerical parity with the
// PyTorch twin is tests/test_lfq_vae_parity.py.
#include <catch2/catch.hpp>

#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/lfq.hpp"
#include "model/lfq_vae.hpp"
#include "model/safetensors.hpp"

namespace fs = std::filesystem;
using unihm::LfqBitOrder;
using unihm::LfqQuantizer;
using unihm::LfqVae;
using unihm::RowMatrixF;
using unihm::TensorToWrite;
using unihm::WeightFileError;

namespace {

// ---- a random LFQ-VAE file written from the tensor list documented in lfq_vae.hpp -----------------
struct SmallConfig {
  int input_dim = 63, width = 128, res_blocks = 2, heads = 8, code_dim = 13;
  std::vector<int> mult{1, 2, 4};
  int ch(int s) const { return width * mult[static_cast<std::size_t>(s)]; }
  int stages() const { return static_cast<int>(mult.size()); }
};

class RandomTensors {
 public:
  explicit RandomTensors(unsigned seed) : rng_(seed) {}
  void add(const std::string& name, std::vector<std::int64_t> shape, float scale, float offset = 0.0f) {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    std::normal_distribution<float> normal(0.0f, scale);
    std::vector<float> v(static_cast<std::size_t>(n));
    for (float& x : v) x = offset + normal(rng_);
    out.push_back({"vae." + name, std::move(shape), std::move(v)});
  }
  void conv(const std::string& name, int in, int o, int k) {  // LeCun-scaled weights (activations stay ~1)
    add(name + ".weight", {o, in, k}, std::sqrt(1.0f / static_cast<float>(in * k)));
    add(name + ".bias", {o}, 0.05f);
  }
  void attention(const std::string& name, int w) {
    add(name + "_norm.weight", {w}, 0.1f, 1.0f);
    add(name + "_norm.bias", {w}, 0.1f);
    add(name + ".in_proj_weight", {3 * w, w}, std::sqrt(1.0f / static_cast<float>(w)));
    add(name + ".in_proj_bias", {3 * w}, 0.05f);
    add(name + ".out_proj.weight", {w, w}, std::sqrt(1.0f / static_cast<float>(w)));
    add(name + ".out_proj.bias", {w}, 0.05f);
  }
  void blocks(const std::string& name, int c, int n) {
    for (int j = 0; j < n; ++j) {
      conv(name + ".blocks." + std::to_string(j) + ".conv1", c, c, 3);
      conv(name + ".blocks." + std::to_string(j) + ".conv2", c, c, 1);
    }
  }
  std::vector<TensorToWrite> out;

 private:
  std::mt19937 rng_;
};

std::vector<TensorToWrite> random_vae_tensors(const SmallConfig& c, unsigned seed) {
  RandomTensors t(seed);
  t.add("mean", {c.input_dim}, 0.2f);
  t.add("std", {c.input_dim}, 0.05f, 0.5f);
  t.conv("encoder.in_conv", c.input_dim, c.ch(0), 3);
  for (int s = 0; s < c.stages(); ++s) {
    t.conv("encoder.stages." + std::to_string(s) + ".down", c.ch(s == 0 ? 0 : s - 1), c.ch(s), 4);
    t.blocks("encoder.stages." + std::to_string(s), c.ch(s), c.res_blocks);
  }
  const int last = c.ch(c.stages() - 1);
  if (c.heads) t.attention("encoder.attn", last);
  t.conv("encoder.out_conv", last, c.code_dim, 3);
  t.conv("decoder.in_conv", c.code_dim, last, 3);
  if (c.heads) t.attention("decoder.attn", last);
  for (int i = 0; i < c.stages(); ++i) {
    const int s = c.stages() - 1 - i;
    t.blocks("decoder.stages." + std::to_string(i), c.ch(s), c.res_blocks);
    t.conv("decoder.stages." + std::to_string(i) + ".up_conv", c.ch(s), c.ch(s == 0 ? 0 : s - 1), 3);
  }
  t.conv("decoder.out_conv1", c.ch(0), c.ch(0), 3);
  t.conv("decoder.out_conv2", c.ch(0), c.input_dim, 3);
  return t.out;
}

std::map<std::string, std::string> vae_metadata(const SmallConfig& c) {
  std::string mult;
  for (int m : c.mult) mult += (mult.empty() ? "" : ",") + std::to_string(m);
  return {{"vae.input_dim", std::to_string(c.input_dim)}, {"vae.width", std::to_string(c.width)},
          {"vae.multipliers", mult}, {"vae.res_blocks", std::to_string(c.res_blocks)},
          {"vae.attention_heads", std::to_string(c.heads)}, {"vae.code_dim", std::to_string(c.code_dim)},
          {"vae.bit_order", "lsb_first"}};
}

std::string write_vae(const std::string& name, const std::vector<TensorToWrite>& tensors,
                      const std::map<std::string, std::string>& meta) {
  const fs::path dir = fs::temp_directory_path() / ("unihm_test_lfq_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / name).string();
  unihm::save_safetensors(path, tensors, meta);
  return path;
}

LfqVae load_vae(const std::string& path) { return LfqVae::load(unihm::SafetensorsFile::open(path)); }

// A smooth pose curve (T, D) of amplitude ~0.5 rad.
RowMatrixF smooth_motion(int frames, int dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 6.2831853f);
  RowMatrixF m(frames, dims);
  for (int d = 0; d < dims; ++d) {
    const float f1 = 0.02f + 0.1f * u(rng) / 6.28f, p1 = u(rng), p2 = u(rng);
    for (int t = 0; t < frames; ++t)
      m(t, d) = 0.4f * std::sin(f1 * t + p1) + 0.1f * std::sin(3.1f * f1 * t + p2);
  }
  return m;
}

void expect_weight_error(const std::string& path, const std::string& tensor, const std::string& words) {
  try {
    load_vae(path);
    FAIL("accepted " << path);
  } catch (const WeightFileError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(e.tensor() == tensor);
    CHECK(msg.find(words) != std::string::npos);
  }
}

}  // namespace

TEST_CASE("LFQ bit orders: lsb_first weights 2^d, msb_first 2^(D-1-d)", "[lfq]") {
  RowMatrixF z = RowMatrixF::Constant(3, 4, -1.0f);
  z(0, 0) = 0.3f;                            // only dimension 0 positive
  z(1, 3) = 2.0f;                            // only dimension 3
  z(2, 0) = z(2, 1) = 1e-30f, z(2, 3) = 5.f;  // tiny positives count as +1
  const LfqQuantizer lsb(4, LfqBitOrder::LsbFirst), msb(4, LfqBitOrder::MsbFirst);
  CHECK(lsb.indices(z) == std::vector<std::int64_t>{1, 8, 11});
  CHECK(msb.indices(z) == std::vector<std::int64_t>{8, 1, 13});
  CHECK(unihm::parse_lfq_bit_order("msb_first") == LfqBitOrder::MsbFirst);
  CHECK(std::string(unihm::lfq_bit_order_name(LfqBitOrder::LsbFirst)) == "lsb_first");
  CHECK_THROWS_AS(unihm::parse_lfq_bit_order("little"), std::invalid_argument);
}

TEST_CASE("LFQ: every one of the 8192 codes survives index -> code -> index in both orders", "[lfq]") {
  for (LfqBitOrder order : {LfqBitOrder::LsbFirst, LfqBitOrder::MsbFirst}) {
    const LfqQuantizer q(13, order);
    REQUIRE(q.num_codes() == 8192);
    std::vector<std::int64_t> all(8192);
    for (std::int64_t i = 0; i < 8192; ++i) all[static_cast<std::size_t>(i)] = i;
    const RowMatrixF codes = q.codes(all);
    CHECK((codes.array().abs() == 1.0f).all());
    CHECK(q.indices(codes) == all);
    CHECK(q.quantize(codes) == codes);
    // Scaled codes (a latent near but not on the code) give the same index.
    CHECK(q.indices(0.01f * codes) == all);
  }
  // Index 1 is dimension 0 set (lsb) or dimension 12 set (msb).
  const RowMatrixF one_lsb = LfqQuantizer(13, LfqBitOrder::LsbFirst).codes({1});
  const RowMatrixF one_msb = LfqQuantizer(13, LfqBitOrder::MsbFirst).codes({1});
  CHECK(one_lsb(0, 0) == 1.0f);
  CHECK(one_lsb.rightCols(12).sum() == -12.0f);
  CHECK(one_msb(0, 12) == 1.0f);
  CHECK(one_msb.leftCols(12).sum() == -12.0f);
}

TEST_CASE("LFQ: zero (and -0, NaN) quantise to -1, positives to +1", "[lfq]") {
  RowMatrixF z(1, 4);
  z << 0.0f, -0.0f, std::nanf(""), 1e-7f;
  const LfqQuantizer q(4, LfqBitOrder::LsbFirst);
  const RowMatrixF s = q.quantize(z);
  CHECK(s(0, 0) == -1.0f);
  CHECK(s(0, 1) == -1.0f);
  CHECK(s(0, 2) == -1.0f);
  CHECK(s(0, 3) == 1.0f);
  CHECK(q.indices(z) == std::vector<std::int64_t>{8});
}

TEST_CASE("LFQ: wrong sizes and out-of-range tokens are refused", "[lfq]") {
  const LfqQuantizer q(13, LfqBitOrder::LsbFirst);
  CHECK_THROWS_AS(q.indices(RowMatrixF::Zero(2, 12)), std::invalid_argument);
  CHECK_THROWS_AS(q.quantize(RowMatrixF::Zero(2, 14)), std::invalid_argument);
  CHECK_THROWS_WITH(q.codes({0, 8192}), Catch::Contains("token 1 = 8192"));
  CHECK_THROWS_AS(q.codes({-1}), std::invalid_argument);
  CHECK_THROWS_AS(LfqQuantizer(0, LfqBitOrder::LsbFirst), std::invalid_argument);
  CHECK_THROWS_AS(LfqQuantizer(63, LfqBitOrder::LsbFirst), std::invalid_argument);
  CHECK(q.indices(RowMatrixF::Zero(0, 13)).empty());
}

TEST_CASE("LfqVae: shapes, the configuration read from metadata, bad inputs", "[lfq]") {
  SmallConfig c;
  c.width = 16, c.mult = {1, 2}, c.res_blocks = 1, c.heads = 2, c.code_dim = 5, c.input_dim = 7;
  const LfqVae vae = load_vae(write_vae("small.safetensors", random_vae_tensors(c, 3), vae_metadata(c)));
  CHECK(vae.frames_per_token() == 4);
  CHECK(vae.num_codes() == 32);
  CHECK(vae.input_dim() == 7);
  const RowMatrixF motion = smooth_motion(36, 7, 1);
  const RowMatrixF z = vae.encode_latent(motion);
  CHECK(z.rows() == 9);
  CHECK(z.cols() == 5);
  const auto tokens = vae.encode(motion);
  REQUIRE(tokens.size() == 9);
  CHECK(tokens == vae.quantizer().indices(z));
  const RowMatrixF out = vae.decode(tokens);
  CHECK(out.rows() == 36);
  CHECK(out.cols() == 7);
  CHECK(out.allFinite());
  CHECK_THROWS_WITH(vae.encode(smooth_motion(34, 7, 1)), Catch::Contains("multiple of 4"));
  CHECK_THROWS_AS(vae.encode(RowMatrixF::Zero(0, 7)), std::invalid_argument);
  CHECK_THROWS_WITH(vae.encode(smooth_motion(36, 6, 1)), Catch::Contains("columns"));
  RowMatrixF bad = motion;
  bad(3, 2) = std::nanf("");
  CHECK_THROWS_AS(vae.encode(bad), std::invalid_argument);
  CHECK_THROWS_WITH(vae.decode({1, 32}), Catch::Contains("outside [0, 32)"));
  CHECK_THROWS_AS(vae.decode({}), std::invalid_argument);
}

TEST_CASE("LfqVae: missing, mis-shaped and unexpected tensors and bad metadata name the problem", "[lfq]") {
  SmallConfig c;
  c.width = 8, c.mult = {1, 2}, c.res_blocks = 1, c.heads = 1, c.code_dim = 4, c.input_dim = 5;
  const auto good = random_vae_tensors(c, 4);
  const auto meta = vae_metadata(c);
  auto missing = good;
  missing.erase(missing.begin() + 10);
  expect_weight_error(write_vae("missing.safetensors", missing, meta), good[10].name, "missing");
  auto shaped = good;
  for (auto& t : shaped)
    if (t.name == "vae.decoder.stages.1.up_conv.weight") t.shape = {24, 8, 1};  // same size, wrong shape
  expect_weight_error(write_vae("shape.safetensors", shaped, meta), "vae.decoder.stages.1.up_conv.weight", "(8, 8, 3)");
  auto extra = good;
  extra.push_back({"vae.encoder.stages.0.blocks.1.conv1.weight", {8, 8, 3}, std::vector<float>(192, 0.f)});
  expect_weight_error(write_vae("extra.safetensors", extra, meta), "vae.encoder.stages.0.blocks.1.conv1.weight",
                      "unexpected");
  auto bad_std = good;
  bad_std[1].values[2] = 0.0f;
  expect_weight_error(write_vae("std.safetensors", bad_std, meta), "vae.std", "positive");
  for (const auto& [key, value] : std::map<std::string, std::string>{{"vae.bit_order", "middle"},
                                                                    {"vae.multipliers", "1,x"},
                                                                    {"vae.width", "eight"},
                                                                    {"vae.activation", "tanh"},
                                                                    {"vae.frames_per_token", "8"},
                                                                    {"vae.codes", "8192"}}) {
    auto m = meta;
    m[key] = value;
    expect_weight_error(write_vae("meta.safetensors", good, m), "", "'" + key + "'");
  }
  auto no_width = meta;
  no_width.erase("vae.width");
  expect_weight_error(write_vae("nowidth.safetensors", good, no_width), "", "'vae.width' is missing");
}

TEST_CASE("LfqVae (paper size): same result bit for bit with 1 and 2 OpenMP threads", "[lfq]") {
  const SmallConfig c;  // 63 -> 128 x {1, 2, 4}, 13 bits, 8 heads
  const LfqVae vae = load_vae(write_vae("paper.safetensors", random_vae_tensors(c, 5), vae_metadata(c)));
  const RowMatrixF motion = smooth_motion(200, 63, 2);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const RowMatrixF z1 = vae.encode_latent(motion);
  const RowMatrixF y1 = vae.decode(vae.encode(motion));
  omp_set_num_threads(2);
  const RowMatrixF z2 = vae.encode_latent(motion);
  const RowMatrixF y2 = vae.decode(vae.encode(motion));
  omp_set_num_threads(saved);
  CHECK(z1 == z2);
  CHECK(y1 == y2);
  CHECK(z1.rows() == 25);
  CHECK(y1.rows() == 200);
  CHECK(z1.cwiseAbs().maxCoeff() > 0.1f);  // not a degenerate all-zero network
}
