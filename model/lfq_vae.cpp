// The UniHM LFQ-VAE: loading (metadata -> configuration, every tensor checked) and the forward passes.
#include "model/lfq_vae.hpp"

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "model/weight_reader.hpp"

namespace unihm {

namespace {

using Activation = void (*)(RowMatrixF&);

// nn.Conv1d with stride 1 and any dilation: dilated im2col, then the one GEMM of nn::Linear
// (nn::Conv1d has no dilation; its (out, k * in) weight layout is reused as it is).
struct DilatedConv1d {
  nn::Conv1d conv;  // weight (out, k * in), column j * in + c = W[o, c, j]
  int dilation = 1;
  RowMatrixF operator()(const Eigen::Ref<const RowMatrixF>& x) const;
};

RowMatrixF DilatedConv1d::operator()(const Eigen::Ref<const RowMatrixF>& x) const {
  if (dilation == 1) return conv(x);
  if (x.cols() != conv.in)
    throw std::invalid_argument("Conv1d: input has " + std::to_string(x.cols()) + " channels, expected " +
                                std::to_string(conv.in));
  const Eigen::Index t = x.rows(), in = conv.in;
  RowMatrixF cols = RowMatrixF::Zero(t, conv.kernel * in);  // 'same' length: padding = dilation (k - 1) / 2
  for (Eigen::Index r = 0; r < t; ++r)
    for (int j = 0; j < conv.kernel; ++j) {
      const Eigen::Index src = r - conv.padding + static_cast<Eigen::Index>(j) * dilation;
      if (src >= 0 && src < t) cols.row(r).segment(j * in, in) = x.row(src);
    }
  nn::Linear gemm;
  gemm.weight = conv.weight;
  gemm.bias = conv.bias;
  return gemm(cols);
}

struct ResBlock {
  DilatedConv1d conv1;  // k3, dilated
  nn::Conv1d conv2;     // k1
  void apply(RowMatrixF& x, Activation act) const {
    RowMatrixF h = x;
    act(h);
    h = conv1(h);
    act(h);
    x += conv2(h);
  }
};

struct AttentionBlock {
  nn::LayerNorm norm;
  nn::MultiHeadAttention attn;
  void apply(RowMatrixF& x) const {
    RowMatrixF h = x;
    norm.apply(h);
    x += attn.self_attention(h, /*causal=*/false);
  }
};

struct EncoderStage {
  nn::Conv1d down;  // k4 s2 p1: halves the length
  std::vector<ResBlock> blocks;
};

struct DecoderStage {
  std::vector<ResBlock> blocks;
  nn::Conv1d up_conv;  // k3 p1 after nearest upsampling x2
};

// Frame t of the output is frame t / 2 of the input (nn.Upsample(scale_factor=2, mode="nearest")).
RowMatrixF upsample_nearest2(const RowMatrixF& x) {
  RowMatrixF y(2 * x.rows(), x.cols());
  for (Eigen::Index t = 0; t < x.rows(); ++t) y.row(2 * t) = y.row(2 * t + 1) = x.row(t);
  return y;
}

Activation activation_named(const std::string& name) {
  if (name == "relu") return nn::relu;
  if (name == "silu") return nn::silu;
  if (name == "gelu") return nn::gelu;
  throw std::invalid_argument("is not one of relu, silu, gelu");
}

}  // namespace

struct LfqVae::Networks {
  LfqVaeConfig config;
  LfqQuantizer quantizer{13, LfqBitOrder::LsbFirst};
  Activation act = nn::relu;
  Eigen::RowVectorXf mean, std;  // (input_dim): the VAE works on (x - mean) / std
  nn::Conv1d enc_in, enc_out, dec_in, dec_out1, dec_out2;
  std::vector<EncoderStage> enc_stages;
  std::vector<DecoderStage> dec_stages;
  bool has_attention = false;
  AttentionBlock enc_attn, dec_attn;
};

// ----------------------------------------------------------------------------------------------
// Loading

namespace {

[[noreturn]] void bad_meta(const SafetensorsFile& f, const std::string& key, const std::string& value,
                           const std::string& problem) {
  throw WeightFileError(f.path(), "", "metadata '" + key + "' = '" + value + "' " + problem);
}

std::vector<int> parse_multipliers(const SafetensorsFile& f, const std::string& key, const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v <= 0 || v > 1024)
      bad_meta(f, key, text, "is not a comma-separated list of positive integers");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty() || out.size() > 8) bad_meta(f, key, text, "must list 1 to 8 stage multipliers");
  return out;
}

int positive(const SafetensorsFile& f, const WeightReader& r, const std::string& key, int minimum = 1) {
  const int v = r.meta_int(key);
  if (v < minimum) bad_meta(f, key, std::to_string(v), "must be at least " + std::to_string(minimum));
  return v;
}

// The sizes: required, except dilation_growth.
void read_sizes(const SafetensorsFile& f, const WeightReader& r, const std::string& p, LfqVaeConfig& c) {
  c.input_dim = positive(f, r, p + "input_dim");
  c.width = positive(f, r, p + "width");
  if (!f.metadata().count(p + "multipliers"))
    throw WeightFileError(f.path(), "", "metadata '" + p + "multipliers' is missing");
  c.multipliers = parse_multipliers(f, p + "multipliers", f.metadata().at(p + "multipliers"));
  c.res_blocks = positive(f, r, p + "res_blocks", 0);
  c.attention_heads = positive(f, r, p + "attention_heads", 0);
  c.code_dim = positive(f, r, p + "code_dim");
  if (c.code_dim > 30) bad_meta(f, p + "code_dim", std::to_string(c.code_dim), "is above 30");
  c.dilation_growth = r.meta_int(p + "dilation_growth", 3);
  if (c.dilation_growth < 1) bad_meta(f, p + "dilation_growth", std::to_string(c.dilation_growth), "must be >= 1");
}

// The named choices (defaults: relu, lsb_first, layernorm) and the redundant counts, checked.
void read_choices(const SafetensorsFile& f, const WeightReader& r, const std::string& p, LfqVaeConfig& c) {
  c.activation = r.meta_string(p + "activation", "relu");
  try {
    activation_named(c.activation);
  } catch (const std::invalid_argument& e) {
    bad_meta(f, p + "activation", c.activation, e.what());
  }
  const std::string order = r.meta_string(p + "bit_order", "lsb_first");
  if (order != "lsb_first" && order != "msb_first") bad_meta(f, p + "bit_order", order, "is not lsb_first or msb_first");
  c.bit_order = order == "lsb_first" ? LfqBitOrder::LsbFirst : LfqBitOrder::MsbFirst;
  const std::string norm = r.meta_string(p + "attention_norm", "layernorm");
  if (norm != "layernorm") bad_meta(f, p + "attention_norm", norm, "is not 'layernorm' (the only one supported)");
  if (r.meta_int(p + "frames_per_token", c.frames_per_token()) != c.frames_per_token())
    bad_meta(f, p + "frames_per_token", r.meta_string(p + "frames_per_token", ""),
             "disagrees with " + std::to_string(c.stages()) + " stride-2 stages");
  if (r.meta_int(p + "codes", 1 << c.code_dim) != (1 << c.code_dim))
    bad_meta(f, p + "codes", r.meta_string(p + "codes", ""), "is not 2^code_dim");
}

LfqVaeConfig read_config(const SafetensorsFile& f, const std::string& p) {
  const WeightReader r(f, p);
  LfqVaeConfig c;
  read_sizes(f, r, p, c);
  read_choices(f, r, p, c);
  return c;
}

// A WeightReader that remembers every tensor it read, so unexpected leftovers can be refused.
class TrackedReader {
 public:
  TrackedReader(const SafetensorsFile& f, const std::string& prefix) : r_(f, prefix) {}
  nn::Conv1d conv(const std::string& name, int in, int out, int k, int stride, int padding) {
    use(name + ".weight"), use(name + ".bias");
    return r_.conv1d(name, in, out, k, stride, padding);
  }
  DilatedConv1d dilated(const std::string& name, int in, int out, int k, int dilation) {
    return {conv(name, in, out, k, 1, dilation * (k - 1) / 2), dilation};
  }
  AttentionBlock attention(const std::string& name, int width, int heads) {
    use(name + "_norm.weight"), use(name + "_norm.bias");
    for (const char* t : {".in_proj_weight", ".in_proj_bias", ".out_proj.weight", ".out_proj.bias"}) use(name + t);
    return {r_.layer_norm(name + "_norm", width), r_.attention(name, width, heads)};
  }
  Eigen::RowVectorXf vector(const std::string& name, int size) {
    use(name);
    return r_.vector(name, size);
  }
  // Throws WeightFileError for the first tensor under the prefix that nothing read.
  void refuse_leftovers() const {
    const SafetensorsFile& f = r_.file();
    for (const std::string& n : f.names())
      if (n.compare(0, r_.prefix().size(), r_.prefix()) == 0 && !used_.count(n))
        throw WeightFileError(f.path(), n, "unexpected tensor for this configuration (check the " + r_.prefix() +
                                               "* metadata)");
  }

 private:
  void use(const std::string& name) { used_.insert(r_.prefix() + name); }
  WeightReader r_;
  std::set<std::string> used_;
};

std::vector<ResBlock> load_blocks(TrackedReader& r, const std::string& name, const LfqVaeConfig& c, int ch) {
  std::vector<ResBlock> blocks;
  for (int j = 0; j < c.res_blocks; ++j) {
    const std::string b = name + ".blocks." + std::to_string(j);
    int dilation = 1;
    for (int e = 0; e < c.res_blocks - 1 - j; ++e) dilation *= c.dilation_growth;
    blocks.push_back({r.dilated(b + ".conv1", ch, ch, 3, dilation), r.conv(b + ".conv2", ch, ch, 1, 1, 0)});
  }
  return blocks;
}

void load_encoder(TrackedReader& r, const LfqVaeConfig& c, LfqVae::Networks& n) {
  n.enc_in = r.conv("encoder.in_conv", c.input_dim, c.channels(0), 3, 1, 1);
  for (int s = 0; s < c.stages(); ++s) {
    const std::string name = "encoder.stages." + std::to_string(s);
    const int in = c.channels(s == 0 ? 0 : s - 1);
    n.enc_stages.push_back({r.conv(name + ".down", in, c.channels(s), 4, 2, 1), load_blocks(r, name, c, c.channels(s))});
  }
  const int last = c.channels(c.stages() - 1);
  if (n.has_attention) n.enc_attn = r.attention("encoder.attn", last, c.attention_heads);
  n.enc_out = r.conv("encoder.out_conv", last, c.code_dim, 3, 1, 1);
}

void load_decoder(TrackedReader& r, const LfqVaeConfig& c, LfqVae::Networks& n) {
  const int last = c.channels(c.stages() - 1);
  n.dec_in = r.conv("decoder.in_conv", c.code_dim, last, 3, 1, 1);
  if (n.has_attention) n.dec_attn = r.attention("decoder.attn", last, c.attention_heads);
  for (int i = 0; i < c.stages(); ++i) {
    const int s = c.stages() - 1 - i;
    const std::string name = "decoder.stages." + std::to_string(i);
    std::vector<ResBlock> blocks = load_blocks(r, name, c, c.channels(s));
    n.dec_stages.push_back({std::move(blocks), r.conv(name + ".up_conv", c.channels(s), c.channels(s == 0 ? 0 : s - 1), 3, 1, 1)});
  }
  n.dec_out1 = r.conv("decoder.out_conv1", c.channels(0), c.channels(0), 3, 1, 1);
  n.dec_out2 = r.conv("decoder.out_conv2", c.channels(0), c.input_dim, 3, 1, 1);
}

}  // namespace

LfqVae LfqVae::load(const SafetensorsFile& file, const std::string& prefix) {
  auto n = std::make_shared<Networks>();
  n->config = read_config(file, prefix);
  const LfqVaeConfig& c = n->config;
  n->quantizer = LfqQuantizer(c.code_dim, c.bit_order);
  n->act = activation_named(c.activation);
  n->has_attention = c.attention_heads > 0;
  TrackedReader r(file, prefix);
  n->mean = r.vector("mean", c.input_dim);
  n->std = r.vector("std", c.input_dim);
  if (!(n->std.array() > 0.0f).all() || !n->std.allFinite() || !n->mean.allFinite())
    throw WeightFileError(file.path(), prefix + "std", "mean must be finite and std positive and finite");
  load_encoder(r, c, *n);
  load_decoder(r, c, *n);
  r.refuse_leftovers();
  return LfqVae(std::move(n));
}

const LfqVaeConfig& LfqVae::config() const { return net_->config; }
const LfqQuantizer& LfqVae::quantizer() const { return net_->quantizer; }

// ----------------------------------------------------------------------------------------------
// Forward passes

RowMatrixF LfqVae::encode_latent(const Eigen::Ref<const RowMatrixF>& motion) const {
  const Networks& n = *net_;
  const int fpt = frames_per_token();
  if (motion.cols() != input_dim())
    throw std::invalid_argument("LfqVae.encode: motion has " + std::to_string(motion.cols()) + " columns, expected " +
                                std::to_string(input_dim()));
  if (motion.rows() == 0 || motion.rows() % fpt != 0)
    throw std::invalid_argument("LfqVae.encode: " + std::to_string(motion.rows()) +
                                " frames is not a positive multiple of " + std::to_string(fpt));
  if (!motion.allFinite()) throw std::invalid_argument("LfqVae.encode: motion has non-finite values");
  // Division (not multiplication by 1/std) so the result matches the PyTorch twin's (x - mean) / std.
  RowMatrixF x = (motion.rowwise() - n.mean).array().rowwise() / n.std.array();
  x = n.enc_in(x);
  n.act(x);
  for (const EncoderStage& s : n.enc_stages) {
    x = s.down(x);
    for (const ResBlock& b : s.blocks) b.apply(x, n.act);
  }
  if (n.has_attention) n.enc_attn.apply(x);
  return n.enc_out(x);
}

std::vector<std::int64_t> LfqVae::encode(const Eigen::Ref<const RowMatrixF>& motion) const {
  return net_->quantizer.indices(encode_latent(motion));
}

RowMatrixF LfqVae::decode_codes(const Eigen::Ref<const RowMatrixF>& codes) const {
  const Networks& n = *net_;
  if (codes.cols() != code_dim() || codes.rows() == 0)
    throw std::invalid_argument("LfqVae.decode: codes must be (K >= 1, " + std::to_string(code_dim()) + "), got (" +
                                std::to_string(codes.rows()) + ", " + std::to_string(codes.cols()) + ")");
  RowMatrixF x = n.dec_in(codes);
  n.act(x);
  if (n.has_attention) n.dec_attn.apply(x);
  for (const DecoderStage& s : n.dec_stages) {
    for (const ResBlock& b : s.blocks) b.apply(x, n.act);
    x = s.up_conv(upsample_nearest2(x));
  }
  x = n.dec_out1(x);
  n.act(x);
  x = n.dec_out2(x);
  return (x.array().rowwise() * n.std.array()).rowwise() + n.mean.array();
}

RowMatrixF LfqVae::decode(const std::vector<std::int64_t>& tokens) const {
  if (tokens.empty()) throw std::invalid_argument("LfqVae.decode: no tokens");
  return decode_codes(net_->quantizer.codes(tokens));
}

}  // namespace unihm
