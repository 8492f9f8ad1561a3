// The adapters in baselines/: small inputs in the real layouts, values checked, and wrong layouts
// refused with InputError naming the file and key.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "baselines/humanml3d_folder.hpp"
#include "baselines/mdm.hpp"
#include "baselines/mld.hpp"
#include "baselines/momask.hpp"
#include "baselines/omomo_chois.hpp"
#include "baselines/t2m_gpt.hpp"
#include "evaluator/features/humanml3d.hpp"
#include "io/input_error.hpp"
#include "io/npy.hpp"

namespace fs = std::filesystem;
using namespace unihm;
using Catch::Matchers::Contains;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("unihm_test_baselines_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<float> ramp(std::size_t n, float scale = 0.01f, float offset = 0.0f) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = offset + scale * static_cast<float>(i % 1000);
  return v;
}

void save_joints(const fs::path& path, std::vector<std::int64_t> shape, const std::vector<float>& v) {
  save_npy(path.string(), NpyArray::from_float32(std::move(shape), v.data()));
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// Runs f, expects an InputError whose message contains every word.
template <class F>
void expect_input_error(F&& f, std::vector<std::string> words) {
  try {
    f();
    FAIL("no InputError");
  } catch (const InputError& e) {
    for (const auto& w : words) CHECK_THAT(e.what(), Contains(w));
  }
}

}  // namespace

TEST_CASE("MDM: (N, 22, 3, T) is transposed to (N, T, 22, 3), groups are sample indices", "[baselines]") {
  const std::int64_t ns = 2, reps = 2, n = 4, t = 5;
  std::vector<float> motion = ramp(n * 22 * 3 * t, 0.001f);
  std::vector<std::int64_t> lengths = {5, 3, 1, 4};
  baselines::MdmResults r;
  r.motion = NpyArray::from_float32({n, 22, 3, t}, motion.data());
  r.lengths = NpyArray::from_int64({n}, lengths.data());
  r.text = {{"walk"}, {"run"}, {"walk"}, {"run"}};
  r.num_samples = ns;
  r.num_repetitions = reps;
  MotionSet s = baselines::motion_set_from_mdm(r, "results.npy");
  REQUIRE(s.num_motions == 4);
  REQUIRE(s.max_frames == 5);
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t f = 0; f < t; ++f)
      for (int j = 0; j < 22; ++j)
        for (int c = 0; c < 3; ++c) REQUIRE(s.frame(i, f)[j * 3 + c] == motion[((i * 22 + j) * 3 + c) * t + f]);
  CHECK(s.lengths == lengths);
  CHECK(s.group == std::vector<std::int64_t>{0, 1, 0, 1});
  CHECK(s.texts[3][0] == "run");
  CHECK(s.fps == 20.0);

  SECTION("one repetition: no group") {
    r.num_samples = 4;
    r.num_repetitions = 1;
    CHECK(baselines::motion_set_from_mdm(r, "results.npy").group.empty());
  }
  SECTION("N differs from num_samples x num_repetitions") {
    r.num_samples = 3;
    expect_input_error([&] { baselines::motion_set_from_mdm(r, "results.npy"); },
                       {"results.npy", "'motion'", "3 x 2 = 6"});
  }
  SECTION("the (N, T, 22, 3) layout is refused") {
    r.motion = NpyArray::from_float32({n, t, 22, 3}, motion.data());
    expect_input_error([&] { baselines::motion_set_from_mdm(r, "results.npy"); }, {"'motion'", "(N, 22, 3, T)"});
  }
  SECTION("a length beyond T names the sample") {
    lengths[2] = 6;
    r.lengths = NpyArray::from_int64({n}, lengths.data());
    expect_input_error([&] { baselines::motion_set_from_mdm(r, "results.npy"); }, {"'lengths'", "sample 2"});
  }
  SECTION("a NaN within the length names the sample") {
    motion[((3 * 22 + 4) * 3 + 1) * t + 2] = NAN;
    r.motion = NpyArray::from_float32({n, 22, 3, t}, motion.data());
    expect_input_error([&] { baselines::motion_set_from_mdm(r, "results.npy"); },
                       {"'motion'", "sample 3", "joint 4, frame 2"});
  }
  SECTION("captions must match N") {
    r.text.pop_back();
    expect_input_error([&] { baselines::motion_set_from_mdm(r, "results.npy"); }, {"'text'", "3 captions"});
  }
}

TEST_CASE("T2M-GPT: <name>_pred.npy (1, T, 22, 3), padded to the longest, side captions", "[baselines]") {
  fs::path dir = fresh_dir("t2m_gpt");
  auto a = ramp(4 * 66, 0.01f, 1.0f), b = ramp(2 * 66, 0.01f, -1.0f);
  save_joints(dir / "b_pred.npy", {1, 2, 22, 3}, b);
  save_joints(dir / "a_pred.npy", {1, 4, 22, 3}, a);
  write_text(dir / "a.txt", "first\nsecond\n");
  write_text(dir / "b.txt", "only\n");
  MotionSet s = baselines::convert_t2m_gpt(dir.string());
  REQUIRE(s.num_motions == 2);
  CHECK(s.lengths == std::vector<std::int64_t>{4, 2});
  CHECK(s.frame(0, 3)[65] == a[3 * 66 + 65]);
  CHECK(s.frame(1, 1)[0] == b[66]);
  CHECK(s.frame(1, 2)[0] == 0.0f);  // padding
  CHECK(s.texts == std::vector<std::vector<std::string>>{{"first", "second"}, {"only", ""}});
  CHECK(s.group.empty());

  save_joints(dir / "b_pred.npy", {2, 22, 3}, b);
  expect_input_error([&] { baselines::convert_t2m_gpt(dir.string()); }, {"b_pred.npy", "(1, T, 22, 3)", "(2, 22, 3)"});
  expect_input_error([&] { baselines::convert_t2m_gpt((dir / "none").string()); }, {"none", "not a folder"});
}

TEST_CASE("MoMask: ordered by (k, r), group = k, L checked against the array", "[baselines]") {
  fs::path dir = fresh_dir("momask");
  save_joints(dir / "sample1_repeat0_len3.npy", {3, 22, 3}, ramp(3 * 66, 0.01f, 3.0f));
  save_joints(dir / "sample0_repeat1_len2.npy", {2, 22, 3}, ramp(2 * 66, 0.01f, 2.0f));
  save_joints(dir / "sample0_repeat0_len4.npy", {4, 22, 3}, ramp(4 * 66, 0.01f, 1.0f));
  save_joints(dir / "sample0_repeat0_len4_ik.npy", {4, 22, 3}, ramp(4 * 66, 0.01f, 9.0f));
  write_text(dir / "prompts.txt", "a person walks#4\nwaves\n");
  MotionSet s = baselines::convert_momask(dir.string(), (dir / "prompts.txt").string());
  REQUIRE(s.num_motions == 3);
  CHECK(s.group == std::vector<std::int64_t>{0, 0, 1});
  CHECK(s.lengths == std::vector<std::int64_t>{4, 2, 3});
  CHECK(s.frame(0, 0)[0] == 1.0f);
  CHECK(s.frame(1, 0)[0] == 2.0f);
  CHECK(s.frame(2, 0)[0] == 3.0f);
  CHECK(s.texts[0][0] == "a person walks");
  CHECK(s.texts[2][0] == "waves");
  MotionSet ik = baselines::convert_momask(dir.string(), "", true);
  CHECK(ik.num_motions == 1);
  CHECK(ik.frame(0, 0)[0] == 9.0f);

  save_joints(dir / "sample2_repeat0_len5.npy", {4, 22, 3}, ramp(4 * 66));
  expect_input_error([&] { baselines::convert_momask(dir.string()); }, {"sample2_repeat0_len5.npy", "4 frames", "len5"});
  fs::remove(dir / "sample2_repeat0_len5.npy");
  save_joints(dir / "sample0_repeat0_len4x.npy", {4, 22, 3}, ramp(4 * 66));
  expect_input_error([&] { baselines::convert_momask(dir.string()); },
                     {"sample0_repeat0_len4x.npy", "not a MoMask output name"});
}

TEST_CASE("MoMask: a prompt missing for a sample is an error", "[baselines]") {
  fs::path dir = fresh_dir("momask_prompts");
  save_joints(dir / "sample0_repeat0_len2.npy", {2, 22, 3}, ramp(2 * 66));
  save_joints(dir / "sample1_repeat0_len2.npy", {2, 22, 3}, ramp(2 * 66));
  write_text(dir / "prompts.txt", "only one\n");
  expect_input_error([&] { baselines::convert_momask(dir.string(), (dir / "prompts.txt").string()); },
                     {"prompts.txt", "1 prompt lines", "sample 1"});
}

TEST_CASE("MLD: <name>.npy (T, 22, 3) with the demo's <name>.txt", "[baselines]") {
  fs::path dir = fresh_dir("mld");
  save_joints(dir / "x.npy", {3, 22, 3}, ramp(3 * 66, 0.01f, 5.0f));
  write_text(dir / "x.txt", "a person sits\n");
  MotionSet s = baselines::convert_mld(dir.string());
  CHECK(s.num_motions == 1);
  CHECK(s.frame(0, 2)[1] == ramp(3 * 66, 0.01f, 5.0f)[2 * 66 + 1]);
  CHECK(s.texts[0][0] == "a person sits");
  save_joints(dir / "y.npy", {3, 21, 3}, ramp(3 * 63));
  expect_input_error([&] { baselines::convert_mld(dir.string()); }, {"y.npy", "(T, 22, 3)", "(3, 21, 3)"});
  save_joints(dir / "y.npy", {3, 22, 3}, ramp(3 * 66));
  expect_input_error([&] { baselines::convert_mld(dir.string()); }, {"y.txt", "missing caption file"});
}

TEST_CASE("HumanML3D: 40 <= T < 200, segments, features from new_joint_vecs", "[baselines]") {
  fs::path root = fresh_dir("hml");
  for (const char* sub : {"new_joints", "new_joint_vecs", "texts"}) fs::create_directories(root / sub);
  auto write_id = [&](const std::string& id, std::int64_t t, const std::string& captions, std::int64_t vec_t = -1) {
    save_joints(root / "new_joints" / (id + ".npy"), {t, 22, 3}, ramp(t * 66, 0.001f, 0.5f));
    std::vector<double> v(static_cast<std::size_t>((vec_t < 0 ? t : vec_t) * 263));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.5 * static_cast<double>(i % 263);
    save_npy((root / "new_joint_vecs" / (id + ".npy")).string(),
             NpyArray::from_float64({vec_t < 0 ? t : vec_t, 263}, v.data()));
    write_text(root / "texts" / (id + ".txt"), captions);
  };
  const std::string walk = "a man walks.#a/DET man/NOUN walk/VERB#0.0#0.0";
  const std::string seg = "he turns.#he/PRON turn/VERB#1.0#3.5";  // frames 20..70
  write_id("000001", 100, walk + "\n" + seg + "\n");
  write_id("000002", 20, walk + "\n");
  write_id("000003", 250, walk + "\n");
  write_text(root / "test.txt", "000001\n000002\n000003\n");
  baselines::HumanML3DConversion c = baselines::convert_humanml3d(root.string());
  REQUIRE(c.set.num_motions == 2);
  CHECK(c.dropped_length == 2);
  CHECK(c.segment_items == 1);
  CHECK(c.set.lengths == std::vector<std::int64_t>{100, 50});
  CHECK(c.set.texts == std::vector<std::vector<std::string>>{{walk}, {seg}});
  CHECK(c.set.frame(1, 0)[0] == c.set.frame(0, 20)[0]);
  const NpyArray& f = c.set.extras.at("features");
  CHECK(f.shape == std::vector<std::int64_t>{2, 100, 263});
  CHECK(f.to_float32()[5] == 2.5f);
  CHECK_THAT(c.summary(), Contains("2 ids dropped for their length"));

  SECTION("features and joints of different T") {
    write_id("000001", 100, walk + "\n", 99);
    expect_input_error([&] { baselines::convert_humanml3d(root.string()); },
                       {"new_joint_vecs/000001.npy", "99 frames", "has 100"});
  }
  SECTION("a malformed caption line") {
    write_text(root / "texts" / "000001.txt", walk + "\nno hashes here\n");
    expect_input_error([&] { baselines::convert_humanml3d(root.string()); }, {"texts/000001.txt", "line 2"});
  }
  SECTION("a missing file of an id") {
    fs::remove(root / "new_joints" / "000003.npy");
    expect_input_error([&] { baselines::convert_humanml3d(root.string()); }, {"new_joints/000003.npy", "missing"});
  }
  SECTION("a split file given by path") {
    write_text(root / "mine.txt", "000001\n");
    baselines::HumanML3DOptions o;
    o.split = (root / "mine.txt").string();
    o.segments = false;
    CHECK(baselines::convert_humanml3d(root.string(), o).set.num_motions == 1);
  }
}

TEST_CASE("OMOMO/CHOIS: z-up to y-up, SMPL joints, object pose", "[baselines]") {
  const std::int64_t t = 3;
  std::vector<float> trans = {0.1f, 0.2f, 0.3f, 0.0f, 1.0f, 0.0f, -0.5f, 0.0f, 2.0f};
  std::vector<float> orient = {1.5707963f, 0, 0, 0, 0, 3.14159f, 0.3f, -0.2f, 0.1f};
  std::vector<float> pose = ramp(t * 63, 0.002f);
  std::vector<float> rot(t * 9, 0.0f);
  for (int f = 0; f < t; ++f) rot[9 * f + 0] = rot[9 * f + 4] = rot[9 * f + 8] = 1.0f;
  rot[9 * 2 + 0] = 0, rot[9 * 2 + 1] = -1, rot[9 * 2 + 3] = 1, rot[9 * 2 + 4] = 0;  // 90 deg about z at frame 2
  std::vector<float> otrans = {1, 2, 3, 0, 0, 0, 4, 5, 6};
  baselines::HoiSequence seq;
  seq.label = "seq.npz";
  seq.arrays["trans"] = NpyArray::from_float32({t, 3}, trans.data());
  seq.arrays["root_orient"] = NpyArray::from_float32({t, 3}, orient.data());
  seq.arrays["pose_body"] = NpyArray::from_float32({t, 21, 3}, pose.data());
  seq.arrays["obj_name"] = NpyArray::from_strings({}, {"chair"});
  seq.arrays["obj_rot"] = NpyArray::from_float32({t, 3, 3}, rot.data());
  seq.arrays["obj_trans"] = NpyArray::from_float32({t, 3, 1}, otrans.data());
  float scale = 1.0f;
  seq.arrays["obj_scale"] = NpyArray::from_float32({}, &scale);
  MotionSet s = baselines::convert_omomo_chois({seq});
  REQUIRE(s.num_motions == 1);
  CHECK(s.fps == 30.0);

  // a known point: (1, 2, 3) -> (1, 3, -2)
  std::vector<float> ot = s.extras.at("object_trans").to_float32();
  CHECK(ot[0] == 1.0f);
  CHECK(ot[1] == 3.0f);
  CHECK(ot[2] == -2.0f);
  // joints = C * FK(z-up)
  std::vector<float> zup(t * 66);
  smpl_joints_from_axis_angle(orient.data(), pose.data(), trans.data(), static_cast<int>(t), nullptr, zup.data());
  for (std::int64_t f = 0; f < t; ++f)
    for (int j = 0; j < 22; ++j) {
      const float* z = &zup[(f * 22 + j) * 3];
      const float* y = s.frame(0, f) + 3 * j;
      REQUIRE(y[0] == Approx(z[0]).margin(1e-5));
      REQUIRE(y[1] == Approx(z[2]).margin(1e-5));
      REQUIRE(y[2] == Approx(-z[1]).margin(1e-5));
    }
  // stored SMPL parameters reproduce the joints (also at a rotation of ~pi)
  std::vector<float> again(t * 66);
  std::vector<float> ro = s.extras.at("root_orient").to_float32(), rt = s.extras.at("root_trans").to_float32(),
                     bp = s.extras.at("body_pose").to_float32();
  smpl_joints_from_axis_angle(ro.data(), bp.data(), rt.data(), static_cast<int>(t), nullptr, again.data());
  for (std::size_t k = 0; k < again.size(); ++k) REQUIRE(again[k] == Approx(s.joints[k]).margin(1e-4));
  // object_rot' = C R: frame 2, R = Rz(90): C R = [[0,-1,0],[0,0,1],[-1,0,0]]
  std::vector<float> orr = s.extras.at("object_rot").to_float32();
  const float want[9] = {0, -1, 0, 0, 0, 1, -1, 0, 0};
  for (int k = 0; k < 9; ++k) CHECK(orr[18 + k] == Approx(want[k]).margin(1e-6));
  CHECK(s.extras.at("object_name").to_strings()[0] == "chair");

  SECTION("a constant scale is object_scale; one varying in time is refused unless folded") {
    scale = 2.0f;
    seq.arrays["obj_scale"] = NpyArray::from_float32({}, &scale);
    CHECK(baselines::convert_omomo_chois({seq}).extras.at("object_scale").to_float32()[0] == 2.0f);
    const float varying[3] = {1.0f, 2.0f, 2.0f};
    seq.arrays["obj_scale"] = NpyArray::from_float32({t}, varying);
    expect_input_error([&] { baselines::convert_omomo_chois({seq}); }, {"seq.npz", "'obj_scale'", "frame 1"});
    baselines::HoiOptions o;
    o.fold_scale = true;
    MotionSet folded = baselines::convert_omomo_chois({seq}, o);
    CHECK(folded.extras.at("object_rot").to_float32()[18 + 1] == Approx(-2.0f));
  }
  SECTION("wrong layouts name the key") {
    seq.arrays["pose_body"] = NpyArray::from_float32({t, 23, 3}, ramp(t * 69).data());
    expect_input_error([&] { baselines::convert_omomo_chois({seq}); }, {"seq.npz", "'pose_body'", "(T, 63)"});
    seq.arrays.erase("pose_body");
    expect_input_error([&] { baselines::convert_omomo_chois({seq}); }, {"'pose_body'", "missing"});
  }
  SECTION("object keys come together") {
    seq.arrays.erase("obj_trans");
    expect_input_error([&] { baselines::convert_omomo_chois({seq}); }, {"'obj_trans'", "together"});
  }
  SECTION("the T of every key agrees") {
    seq.arrays["obj_rot"] = NpyArray::from_float32({2, 3, 3}, rot.data());
    expect_input_error([&] { baselines::convert_omomo_chois({seq}); }, {"'obj_rot'", "T = 3"});
  }
}
