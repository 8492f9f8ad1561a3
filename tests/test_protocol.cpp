#include <catch2/catch.hpp>

#include <cmath>
#include <map>

#include "io/input_error.hpp"
#include "evaluator/protocol.hpp"
#include "evaluator/random_streams.hpp"

using namespace unihm;

namespace {
// A small set of random-walk motions with distinct lengths, so crops and features are non-trivial.
MotionSet random_walks(std::int64_t n, std::int64_t t, std::uint32_t seed, float step = 0.02f) {
  MotionSet s;
  s.num_motions = n;
  s.max_frames = t;
  s.fps = 20;
  s.joints.assign(static_cast<std::size_t>(n * t * kNumJoints * 3), 0.0f);
  s.lengths.resize(n);
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, step);
  for (std::int64_t i = 0; i < n; ++i) {
    s.lengths[i] = 40 + static_cast<std::int64_t>(rng() % static_cast<std::uint32_t>(t - 40 + 1));
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) {
        float x = 0.1f * j + 0.3f * c;
        for (std::int64_t f = 0; f < s.lengths[i]; ++f) s.frame(i, f)[j * 3 + c] = (x += g(rng));
      }
  }
  return s;
}
}  // namespace

TEST_CASE("crops follow Guo et al.'s rule and are reproducible", "[protocol]") {
  const MotionSet s = random_walks(600, 196, 1);
  const auto a = draw_crops(s.lengths, 4, 3, 7, 0, 1);
  const auto b = draw_crops(s.lengths, 4, 3, 7, 0, 1);
  const auto other_rep = draw_crops(s.lengths, 4, 3, 7, 1, 1);
  int shorter = 0, differ = 0;
  for (std::int64_t i = 0; i < s.num_motions; ++i) {
    const std::int64_t full = 4 * (s.lengths[i] / 4);
    REQUIRE(a[i].start == b[i].start);
    REQUIRE(a[i].length == b[i].length);
    REQUIRE((a[i].length == full || a[i].length == full - 4));
    REQUIRE(a[i].start >= 0);
    REQUIRE(a[i].start + a[i].length <= s.lengths[i]);
    shorter += a[i].length == full - 4;
    differ += (a[i].start != other_rep[i].start || a[i].length != other_rep[i].length);
  }
  // One in three is one unit shorter: 200 expected, binomial std about 11.5.
  CHECK(shorter > 150);
  CHECK(shorter < 250);
  CHECK(differ > 300);
}

TEST_CASE("protocol scores ground truth near zero and a shifted set worse", "[protocol]") {
  const MotionSet gt = random_walks(400, 120, 2);
  MotionSet faster = random_walks(400, 120, 3, 0.05f);
  ProtocolSettings settings;
  settings.replications = 3;
  settings.seed = 5;
  WeightFreeExtractor fx(MotionFeatureKind::kinetic);
  const ScoreReport r = run_protocol(gt, {{"faster", &faster, nullptr}}, fx, settings);
  REQUIRE(r.rows.size() == 2);
  REQUIRE(r.rows[0].ground_truth);
  const auto* fid_gt = r.rows[0].find("fid");
  const auto* fid_fast = r.rows[1].find("fid");
  REQUIRE(fid_gt != nullptr);
  REQUIRE(fid_fast != nullptr);
  CHECK(fid_gt->values.size() == 3);
  CHECK(fid_gt->summary.mean < 0.2 * fid_fast->summary.mean);
  CHECK(r.rows[0].find("diversity") != nullptr);
  CHECK(r.rows[0].find("r_precision_top1") == nullptr);  // weight-free features embed no text

  const ScoreReport again = run_protocol(gt, {{"faster", &faster, nullptr}}, fx, settings);
  CHECK(again.rows[1].find("fid")->values == fid_fast->values);
}

TEST_CASE("weight-free features memoised across replications equal a fresh computation", "[protocol]") {
  const MotionSet gt = random_walks(300, 150, 4);
  const MotionSet gen = random_walks(300, 150, 5, 0.03f);
  for (MotionFeatureKind kind : {MotionFeatureKind::kinetic, MotionFeatureKind::geometric}) {
    WeightFreeExtractor memo(kind);
    memo.fit(gt);
    for (int rep = 0; rep < 4; ++rep) {  // crops repeat across replications: later ones come from the memo
      const auto crops = draw_crops(gen.lengths, 4, 3, 11, rep, 1);
      const RowMatrixF got = memo.embed_motions(gen, crops);
      WeightFreeExtractor fresh(kind);
      fresh.fit(gt);
      const RowMatrixF want = fresh.embed_motions(gen, crops);
      REQUIRE(got.rows() == 300);
      CHECK((got.array() == want.array()).all());  // bit for bit
    }
    memo.clear_cache();
    const auto crops = draw_crops(gen.lengths, 4, 3, 11, 0, 1);
    const RowMatrixF after = memo.embed_motions(gen, crops);
    WeightFreeExtractor fresh(kind);
    fresh.fit(gt);
    CHECK((after.array() == fresh.embed_motions(gen, crops).array()).all());
  }
}

TEST_CASE("multimodality groups must be complete and large enough", "[protocol]") {
  const MotionSet gt = random_walks(200, 80, 4);
  MotionSet mm = random_walks(5 * 11, 80, 5);
  mm.group.resize(mm.num_motions);
  for (std::int64_t i = 0; i < mm.num_motions; ++i) mm.group[i] = i % 5;
  ProtocolSettings settings;
  settings.replications = 2;
  WeightFreeExtractor fx(MotionFeatureKind::kinetic);
  const ScoreReport r = run_protocol(gt, {{"m", &gt, &mm}}, fx, settings);
  REQUIRE(r.rows[1].find("multimodality") != nullptr);
  CHECK(r.rows[1].find("multimodality")->summary.mean > 0);

  mm.group[0] = 7;  // now one group has 1 motion and group 0 has 10
  CHECK_THROWS_AS(run_protocol(gt, {{"m", &gt, &mm}}, fx, settings), InputError);
  MotionSet too_few = random_walks(5 * 10, 80, 6);
  too_few.group.resize(too_few.num_motions);
  for (std::int64_t i = 0; i < too_few.num_motions; ++i) too_few.group[i] = i % 5;
  CHECK_THROWS_WITH(run_protocol(gt, {{"m", &gt, &too_few}}, fx, settings),
                    Catch::Contains("more than 10 repeats"));
}

TEST_CASE("motions too short to crop are named", "[protocol]") {
  MotionSet gt = random_walks(50, 60, 8);
  gt.lengths[17] = 3;
  ProtocolSettings settings;
  WeightFreeExtractor fx(MotionFeatureKind::kinetic);
  CHECK_THROWS_WITH(run_protocol(gt, {}, fx, settings), Catch::Contains("sample 17"));
}
