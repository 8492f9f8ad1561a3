#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include "io/input_error.hpp"
#include "io/motion_set.hpp"

namespace fs = std::filesystem;
using unihm::InputError;
using unihm::MotionSet;
using unihm::NpyArray;
using unihm::NpzArchive;

namespace {

constexpr std::int64_t N = 5, T = 12;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("unihm_test_motion_set_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

MotionSet valid_set() {
  MotionSet s;
  s.num_motions = N;
  s.max_frames = T;
  s.fps = 20.0;
  s.joints.resize(N * T * 22 * 3);
  for (std::size_t i = 0; i < s.joints.size(); ++i) s.joints[i] = 0.001f * static_cast<float>(i % 997);
  s.lengths = {12, 10, 1, 7, 12};
  s.texts = {{"a person walks", "someone walks"}, {"naïve jump", "跳ぶ"}, {"🚶", ""}, {"x", "y"}, {"z", "w"}};
  s.group = {0, 0, 1, 1, 2};
  std::vector<float> trans(N * T * 3, 0.5f);
  s.extras["root_trans"] = NpyArray::from_float32({N, T, 3}, trans.data());
  s.extras["object_name"] = NpyArray::from_strings({N}, {"chair", "table", "box", "chair", "sofa"});
  return s;
}

// The arrays of a valid file, to be spoiled one at a time.
NpzArchive valid_archive() {
  return unihm::motion_set_to_archive(valid_set());
}

std::string load_error(const NpzArchive& arrays, const fs::path& path) {
  unihm::save_npz(path.string(), arrays);
  try {
    unihm::load_motion_set(path.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The message names the file, the key and (when >= 0) the sample, and says `what`.
void check_error(const std::string& msg, const fs::path& path, const std::string& key, std::int64_t sample,
                 const std::string& what) {
  INFO(msg);
  REQUIRE(!msg.empty());
  CHECK(msg.find(path.string()) != std::string::npos);
  CHECK(msg.find("key '" + key + "'") != std::string::npos);
  if (sample >= 0) CHECK(msg.find("sample " + std::to_string(sample)) != std::string::npos);
  CHECK(msg.find(what) != std::string::npos);
}

}  // namespace

TEST_CASE("motion set round trips through a file", "[motion_set]") {
  fs::path dir = fresh_dir("round_trip");
  MotionSet s = valid_set();
  std::string path = (dir / "set.npz").string();
  unihm::save_motion_set(path, s);
  MotionSet b = unihm::load_motion_set(path);
  CHECK(b.num_motions == N);
  CHECK(b.max_frames == T);
  CHECK(b.fps == 20.0);
  CHECK(b.joints == s.joints);
  CHECK(b.lengths == s.lengths);
  CHECK(b.texts == s.texts);
  CHECK(!b.texts_flat);
  CHECK(b.group == s.group);
  CHECK(b.source == path);
  REQUIRE(b.extras.size() == 2);
  CHECK(b.extras.at("root_trans").data == s.extras.at("root_trans").data);
  CHECK(b.extras.at("object_name").to_strings() == s.extras.at("object_name").to_strings());
  CHECK(b.first_texts() == std::vector<std::string>{"a person walks", "naïve jump", "🚶", "x", "z"});

  // The stored dtypes are the documented ones.
  NpzArchive raw = unihm::load_npz(path);
  CHECK(raw.at("joints").dtype_name() == "<f4");
  CHECK(raw.at("lengths").dtype_name() == "<i8");
  CHECK(raw.at("fps").dtype_name() == "<f8");
  CHECK(raw.at("fps").shape.empty());
  CHECK(raw.at("texts").shape == std::vector<std::int64_t>{N, 2});
  CHECK(raw.at("group").dtype_name() == "<i8");

  // fps 29.97 survives exactly; flat (N,) texts stay flat; no texts and no group stay absent.
  s.fps = 29.97;
  s.texts = {{"a"}, {"b"}, {"c"}, {"d"}, {"e"}};
  s.texts_flat = true;
  s.group.clear();
  unihm::save_motion_set(path, s);
  raw = unihm::load_npz(path);
  CHECK(raw.at("texts").shape == std::vector<std::int64_t>{N});
  CHECK(!raw.count("group"));
  b = unihm::load_motion_set(path);
  CHECK(b.fps == 29.97);
  CHECK(b.texts_flat);
  CHECK(b.texts == s.texts);
  s.texts.clear();
  unihm::save_motion_set(path, s);
  CHECK(!unihm::load_npz(path).count("texts"));
  CHECK(unihm::load_motion_set(path).first_texts() == std::vector<std::string>(N, ""));
}

TEST_CASE("motion set accepts the documented dtype variants", "[motion_set]") {
  fs::path dir = fresh_dir("variants");
  MotionSet s = valid_set();
  NpzArchive a = valid_archive();
  std::vector<double> j64(s.joints.begin(), s.joints.end());
  a["joints"] = NpyArray::from_float64({N, T, 22, 3}, j64.data());
  std::vector<std::int32_t> l32(s.lengths.begin(), s.lengths.end());
  a["lengths"] = NpyArray::from_int32({N}, l32.data());
  const std::int64_t fps_int = 30;
  a["fps"] = NpyArray::from_int64({1}, &fps_int);
  std::vector<double> feats(N * T * 7, 1.0);
  a["features"] = NpyArray::from_float64({N, T, 7}, feats.data());
  std::vector<float> verts(N * T * 4 * 3, 0.f), rot(N * T * 9, 0.f);
  a["vertices"] = NpyArray::from_float32({N, T, 4, 3}, verts.data());
  a["object_rot"] = NpyArray::from_float32({N, T, 3, 3}, rot.data());
  // NaN in padding frames (past a motion's length) is fine.
  std::size_t pad = ((2 * T + 5) * 22) * 3;  // sample 2 has length 1: frame 5 is padding
  j64[pad] = std::numeric_limits<double>::quiet_NaN();
  a["joints"] = NpyArray::from_float64({N, T, 22, 3}, j64.data());
  std::string path = (dir / "ok.npz").string();
  unihm::save_npz(path, a);
  MotionSet b = unihm::load_motion_set(path);
  CHECK(b.fps == 30.0);
  CHECK(b.lengths == s.lengths);
  CHECK(std::isnan(b.joints[pad]));
  CHECK(b.joints[0] == s.joints[0]);
  CHECK(b.extras.size() == 5);
}

TEST_CASE("motion set rejects each bad input with file, key and sample", "[motion_set]") {
  fs::path dir = fresh_dir("reject");
  fs::path p = dir / "bad.npz";
  MotionSet s = valid_set();

  NpzArchive a = valid_archive();
  a.erase("joints");
  check_error(load_error(a, p), p, "joints", -1, "missing required key");
  a = valid_archive();
  a.erase("fps");
  check_error(load_error(a, p), p, "fps", -1, "missing required key");

  a = valid_archive();
  a["joint"] = a["joints"];
  check_error(load_error(a, p), p, "joint", -1,
              "unknown key; the motion set schema allows: joints, lengths, fps");

  std::vector<std::int32_t> ints(N * T * 66, 0);
  a = valid_archive();
  a["joints"] = NpyArray::from_int32({N, T, 22, 3}, ints.data());
  check_error(load_error(a, p), p, "joints", -1, "wrong dtype: expected float32");

  std::vector<float> j19(N * T * 19 * 3, 0.f);  // 21 is KIT-ML's skeleton (valid); 19 is nobody's
  a = valid_archive();
  a["joints"] = NpyArray::from_float32({N, T, 19, 3}, j19.data());
  check_error(load_error(a, p), p, "joints", -1,
              "expected (N, T, 22, 3) (HumanML3D) or (N, T, 21, 3) (KIT-ML), got (5, 12, 19, 3)");

  a = valid_archive();
  a["joints"] = NpyArray::from_float32({0, T, 22, 3}, nullptr);
  check_error(load_error(a, p), p, "joints", -1, "N = 0");

  std::vector<double> lf(N, 3.0);
  a = valid_archive();
  a["lengths"] = NpyArray::from_float64({N}, lf.data());
  check_error(load_error(a, p), p, "lengths", -1, "wrong dtype");
  a = valid_archive();
  a["lengths"] = NpyArray::from_int64({N - 1}, s.lengths.data());
  check_error(load_error(a, p), p, "lengths", -1, "expected (N,) = (5,), got (4,)");

  for (auto [sample, bad] : {std::pair<std::int64_t, std::int64_t>{2, 0}, {3, 500}, {4, -1}, {0, T + 1}}) {
    std::vector<std::int64_t> l = s.lengths;
    l[sample] = bad;
    a = valid_archive();
    a["lengths"] = NpyArray::from_int64({N}, l.data());
    check_error(load_error(a, p), p, "lengths", sample,
                "length " + std::to_string(bad) + " outside [1, T = 12]");
  }

  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    MotionSet m = valid_set();
    m.frame(3, 5)[7] = bad;  // sample 3 (length 7), frame 5, joint 2, axis y
    a = unihm::motion_set_to_archive(m);
    check_error(load_error(a, p), p, "joints", 3, "at frame 5, joint 2, axis y");
  }

  for (double bad : {0.0, -20.0, std::nan(""), HUGE_VAL}) {
    a = valid_archive();
    a["fps"] = NpyArray::from_float64({}, &bad);
    check_error(load_error(a, p), p, "fps", -1, "positive finite");
  }
  const double two[2] = {20, 30};
  a = valid_archive();
  a["fps"] = NpyArray::from_float64({2}, two);
  check_error(load_error(a, p), p, "fps", -1, "wrong shape");
  a = valid_archive();
  a["fps"] = NpyArray::from_strings({}, {"20"});
  check_error(load_error(a, p), p, "fps", -1, "wrong dtype");

  a = valid_archive();
  a["texts"] = NpyArray::from_strings({N - 2}, {"a", "b", "c"});
  check_error(load_error(a, p), p, "texts", -1, "wrong shape");
  a = valid_archive();
  a["texts"] = NpyArray::from_float64({N}, lf.data());
  check_error(load_error(a, p), p, "texts", -1, "wrong dtype");

  a = valid_archive();
  a["group"] = NpyArray::from_float64({N}, lf.data());
  check_error(load_error(a, p), p, "group", -1, "wrong dtype");

  std::vector<float> t4(N * T * 4, 0.f);
  a = valid_archive();
  a["root_trans"] = NpyArray::from_float32({N, T, 4}, t4.data());
  check_error(load_error(a, p), p, "root_trans", -1, "expected (N, T, 3) = (5, 12, 3), got (5, 12, 4)");
  a = valid_archive();
  a["body_pose"] = NpyArray::from_float32({N, T, 4}, t4.data());
  check_error(load_error(a, p), p, "body_pose", -1, "expected (N, T, 63)");
  a = valid_archive();
  a["object_name"] = NpyArray::from_float32({N}, t4.data());
  check_error(load_error(a, p), p, "object_name", -1, "wrong dtype: expected unicode");
  a = valid_archive();
  a["scene_name"] = NpyArray::from_strings({N, 1}, {"a", "b", "c", "d", "e"});
  check_error(load_error(a, p), p, "scene_name", -1, "wrong shape");
}

TEST_CASE("saving an invalid motion set writes nothing", "[motion_set]") {
  fs::path dir = fresh_dir("save_invalid");
  fs::path p = dir / "out.npz";
  auto check_rejected = [&](const MotionSet& m, const std::string& key, std::int64_t sample) {
    try {
      unihm::save_motion_set(p.string(), m);
      FAIL("saved an invalid set");
    } catch (const InputError& e) {
      check_error(e.what(), p, key, sample, "");
      CHECK(e.key() == key);
      CHECK(e.sample() == sample);
    }
    CHECK(!fs::exists(p));
    CHECK(fs::is_empty(dir));
  };
  MotionSet m = valid_set();
  m.frame(3, 2)[0] = std::nanf("");
  check_rejected(m, "joints", 3);
  m = valid_set();
  m.lengths[1] = 13;
  check_rejected(m, "lengths", 1);
  m = valid_set();
  m.fps = 0;
  check_rejected(m, "fps", -1);
  m = valid_set();
  m.joints.resize(m.joints.size() - 1);
  check_rejected(m, "joints", -1);
  m = valid_set();
  m.texts[4].pop_back();
  check_rejected(m, "texts", 4);
  m = valid_set();
  m.group.pop_back();
  check_rejected(m, "group", -1);
  m = valid_set();
  m.extras["joint"] = m.extras["root_trans"];
  check_rejected(m, "joint", -1);
  m = valid_set();
  m.num_motions = 0;
  m.joints.assign(0, 0.0f);
  m.lengths.clear();
  m.texts.clear();
  m.group.clear();
  m.extras.clear();
  check_rejected(m, "joints", -1);
}

TEST_CASE("subset slices every per-motion array", "[motion_set]") {
  MotionSet s = valid_set();
  MotionSet b = s.subset({4, 1});
  CHECK(b.num_motions == 2);
  CHECK(b.max_frames == T);
  CHECK(b.lengths == std::vector<std::int64_t>{12, 10});
  CHECK(b.group == std::vector<std::int64_t>{2, 0});
  CHECK(b.texts[1] == s.texts[1]);
  CHECK(std::equal(b.frame(0, 0), b.frame(0, 0) + T * 66, s.frame(4, 0)));
  CHECK(std::equal(b.frame(1, 0), b.frame(1, 0) + T * 66, s.frame(1, 0)));
  CHECK(b.extras.at("root_trans").shape == std::vector<std::int64_t>{2, T, 3});
  CHECK(b.extras.at("object_name").to_strings() == std::vector<std::string>{"sofa", "table"});
  REQUIRE_NOTHROW(unihm::validate_motion_set(b, "subset"));
  CHECK_THROWS_AS(s.subset({5}), std::out_of_range);
}
