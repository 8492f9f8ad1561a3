#include "evaluator/reference_embeddings.hpp"

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "io/npz.hpp"

namespace unihm {

namespace {
constexpr int kReferenceFormat = 1;

void fnv1a(std::uint64_t& h, const std::uint8_t* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ bytes[i]) * 0x100000001b3ULL;
}

std::string key_name(const char* what, int rep, std::uint64_t pass) {
  return fmt::format("{}_rep{}_pass{}", what, rep, pass);
}

NpyArray matrix_array(const RowMatrixF& m) { return NpyArray::from_float32({m.rows(), m.cols()}, m.data()); }

const NpyArray& member(const NpzArchive& a, const std::string& path, const std::string& key) {
  auto it = a.find(key);
  if (it == a.end()) throw InputError(path, key, "missing from the reference file");
  return it->second;
}

// A floating-point member's values; a string, integer or boolean member is named, not converted.
const NpyArray& floating(const NpyArray& a, const std::string& path, const std::string& key) {
  if (!a.is_floating()) throw InputError(path, key, "expected a float32 or float64 array");
  return a;
}

RowMatrixF matrix_from(const NpyArray& a, const std::string& path, const std::string& key) {
  if (a.shape.size() != 2 || a.dtype != DType::float32) throw InputError(path, key, "expected a 2-d float32 array");
  RowMatrixF m(a.shape[0], a.shape[1]);
  const auto v = a.to_float32();
  std::copy(v.begin(), v.end(), m.data());
  return m;
}

std::string text_of(const NpzArchive& a, const std::string& path, const std::string& key) {
  const auto s = member(a, path, key).to_strings();
  if (s.size() != 1) throw InputError(path, key, "expected one string");
  return s[0];
}

std::int64_t int_of(const NpzArchive& a, const std::string& path, const std::string& key) {
  const auto v = member(a, path, key).to_int64();
  if (v.size() != 1) throw InputError(path, key, "expected one integer");
  return v[0];
}
}  // namespace

std::string motion_set_hash(const MotionSet& set) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  NpzArchive arrays = motion_set_to_archive(set);
  for (const char* key : {"joints", "lengths", "fps", "texts"}) {
    auto it = arrays.find(key);
    if (it == arrays.end()) continue;
    fnv1a(h, reinterpret_cast<const std::uint8_t*>(key), std::string(key).size());
    const auto bytes = serialize_npy(it->second);
    fnv1a(h, bytes.data(), bytes.size());
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

ReferenceEmbeddings::ReferenceEmbeddings(const MotionSet& ground_truth, FeatureExtractor& fx)
    : gt_(ground_truth), fx_(fx), hash_(motion_set_hash(ground_truth)) {
  fx_.fit(gt_);
  computed();
}

ComputedEmbeddings& ReferenceEmbeddings::computed() {
  if (!computed_) {
    computed_settings_.seed = crops_.seed;
    computed_settings_.random_crops = crops_.random_crops;
    computed_settings_.crop_unit = crops_.crop_unit;
    draws_ = make_stream_draws(crops_.seed);  // only its counter-based crops and captions are used
    computed_ = std::make_unique<ComputedEmbeddings>(fx_, *draws_, computed_settings_);
  }
  return *computed_;
}

void ReferenceEmbeddings::prepare(const ProtocolSettings& s) {
  const CropSettings wanted{s.seed, s.random_crops, s.crop_unit};
  if (!(wanted == crops_)) {
    crops_ = wanted;
    motions_.clear();
    texts_.clear();
    stats_.clear();
    computed_.reset();
    computed();
  }
  const bool paired = s.driver == "paired";
  for (int rep = 0; rep < s.replications; ++rep) {
    const RowMatrixF own = motions(gt_, rep, 1);
    stats(gt_, rep, 1, &own);
    if (!paired) stats(gt_, rep, 0, nullptr);
    if (has_texts() && !gt_.texts.empty()) texts(gt_, rep, 1);
  }
  fx_.clear_cache();  // the extractor's own memo is not needed once the passes are kept
}

RowMatrixF ReferenceEmbeddings::motions(const MotionSet& set, int rep, std::uint64_t pass) {
  if (!is_ground_truth(set) || pass != 1) return computed().motions(set, rep, pass);
  auto it = motions_.find({rep, pass});
  if (it == motions_.end()) it = motions_.emplace(Key{rep, pass}, computed().motions(set, rep, pass)).first;
  return it->second;
}

RowMatrixF ReferenceEmbeddings::texts(const MotionSet& texts_of, int rep, std::uint64_t pass) {
  if (!is_ground_truth(texts_of) || pass != 1) return computed().texts(texts_of, rep, pass);
  auto it = texts_.find({rep, pass});
  if (it == texts_.end()) it = texts_.emplace(Key{rep, pass}, computed().texts(texts_of, rep, pass)).first;
  return it->second;
}

GaussianStats ReferenceEmbeddings::stats(const MotionSet& set, int rep, std::uint64_t pass,
                                         const RowMatrixF* embedded) {
  if (!is_ground_truth(set)) return PassEmbeddings::stats(set, rep, pass, embedded);
  auto it = stats_.find({rep, pass});
  if (it == stats_.end())
    it = stats_.emplace(Key{rep, pass}, gaussian_stats(embedded ? *embedded : computed().motions(set, rep, pass))).first;
  return it->second;
}

void ReferenceEmbeddings::save(const std::string& path) const {
  NpzArchive a;
  const std::int64_t header[4] = {kReferenceFormat, crops_.seed, crops_.random_crops ? 1 : 0, crops_.crop_unit};
  a["format"] = NpyArray::from_int64({}, &header[0]);
  a["seed"] = NpyArray::from_int64({}, &header[1]);
  a["random_crops"] = NpyArray::from_int64({}, &header[2]);
  a["crop_unit"] = NpyArray::from_int64({}, &header[3]);
  a["ground_truth_hash"] = NpyArray::from_strings({}, {hash_});
  a["features"] = NpyArray::from_strings({}, {fx_.name()});
  for (const auto& [k, m] : motions_) a[key_name("motions", k.first, k.second)] = matrix_array(m);
  for (const auto& [k, m] : texts_) a[key_name("texts", k.first, k.second)] = matrix_array(m);
  for (const auto& [k, st] : stats_) {
    const auto d = static_cast<std::int64_t>(st.mu.size());
    a[key_name("mu", k.first, k.second)] = NpyArray::from_float32({d}, st.mu.data());
    a[key_name("sigma", k.first, k.second)] = NpyArray::from_float64({d, d}, st.sigma.data());  // symmetric
    if (st.centred.size() > 0) {  // few rows: the FID's data route needs them (no larger than sigma)
      const RowMatrixD centred = st.centred;
      a[key_name("centred", k.first, k.second)] =
          NpyArray::from_float64({static_cast<std::int64_t>(centred.rows()), d}, centred.data());
    }
  }
  save_npz(path, a, false);
}

void ReferenceEmbeddings::load(const std::string& path) {
  const NpzArchive a = load_npz(path);
  if (int_of(a, path, "format") != kReferenceFormat)
    throw InputError(path, "format", fmt::format("not a unihm-eval reference file of format {}", kReferenceFormat));
  const std::string hash = text_of(a, path, "ground_truth_hash");
  if (hash != hash_)
    throw InputError(path, "ground_truth_hash",
                     fmt::format("made for another ground truth ({}; this one is {})", hash, hash_));
  const std::string features = text_of(a, path, "features");
  if (features != fx_.name())
    throw InputError(path, "features", fmt::format("made with '{}' features, this evaluator uses '{}'", features, fx_.name()));
  crops_ = {static_cast<std::uint32_t>(int_of(a, path, "seed")), int_of(a, path, "random_crops") != 0,
            static_cast<int>(int_of(a, path, "crop_unit"))};
  motions_.clear();
  texts_.clear();
  stats_.clear();
  computed_.reset();
  computed();
  for (const auto& [key, array] : a) {
    int rep = 0;
    unsigned long long pass = 0;
    char what[16] = {};
    if (std::sscanf(key.c_str(), "%15[a-z]_rep%d_pass%llu", what, &rep, &pass) != 3) continue;
    const Key k{rep, static_cast<std::uint64_t>(pass)};
    const std::string w = what;
    if (w == "motions") motions_[k] = matrix_from(array, path, key);
    if (w == "texts") texts_[k] = matrix_from(array, path, key);
    if (w == "mu") {
      const auto& sigma = member(a, path, key_name("sigma", rep, k.second));
      const auto d = static_cast<Eigen::Index>(array.size());
      if (sigma.size() != d * d) throw InputError(path, key_name("sigma", rep, k.second), "expected (D, D)");
      GaussianStats st;
      const auto mu = floating(array, path, key).to_float32();
      st.mu = Eigen::Map<const Eigen::VectorXf>(mu.data(), d);
      const auto s = floating(sigma, path, key_name("sigma", rep, k.second)).to_float64();
      st.sigma = Eigen::Map<const Eigen::MatrixXd>(s.data(), d, d);
      const std::string centred_key = key_name("centred", rep, k.second);
      if (a.count(centred_key)) {
        const auto& c = member(a, path, centred_key);
        if (c.shape.size() != 2 || c.shape[1] != d || c.shape[0] < 2 || c.shape[0] > d)
          throw InputError(path, centred_key, fmt::format("expected (N, {}) with 2 <= N <= {}", d, d));
        const auto values = floating(c, path, centred_key).to_float64();
        st.centred = Eigen::Map<const RowMatrixD>(values.data(), c.shape[0], d);
        if (!st.centred.allFinite()) throw InputError(path, centred_key, "contains NaN or inf");
      }
      stats_[k] = std::move(st);
    }
  }
}

}  // namespace unihm
