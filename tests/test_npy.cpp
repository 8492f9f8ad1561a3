#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "io/input_error.hpp"
#include "io/npy.hpp"

namespace fs = std::filesystem;
using unihm::DType;
using unihm::InputError;
using unihm::NpyArray;

namespace {

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / ("unihm_test_npy_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// A .npy file from a header dict text and `data_bytes` zero bytes, with numpy's padding.
std::vector<std::uint8_t> handmade(const std::string& dict, std::size_t data_bytes, int major = 1) {
  std::size_t prefix = major == 1 ? 10 : 12;
  std::string header = dict;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::vector<std::uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<std::uint8_t>(major), 0};
  std::uint32_t len = static_cast<std::uint32_t>(header.size());
  for (std::size_t b = 0; b < prefix - 8; ++b) out.push_back((len >> (8 * b)) & 0xFF);
  out.insert(out.end(), header.begin(), header.end());
  out.resize(out.size() + data_bytes, 0);
  return out;
}

std::string parse_error(const std::vector<std::uint8_t>& bytes) {
  try {
    unihm::parse_npy(bytes.data(), bytes.size(), "bad.npz", "joints");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void check_names_file_and_key(const std::string& msg, const std::string& expected_part) {
  INFO(msg);
  CHECK(msg.find("bad.npz") != std::string::npos);
  CHECK(msg.find("key 'joints'") != std::string::npos);
  CHECK(msg.find(expected_part) != std::string::npos);
}

NpyArray round_trip(const NpyArray& a) {
  std::vector<std::uint8_t> bytes = unihm::serialize_npy(a);
  return unihm::parse_npy(bytes.data(), bytes.size(), "mem", "k");
}

}  // namespace

TEST_CASE("npy round trips every numeric dtype", "[npy]") {
  const float f32[6] = {1.5f, -2.25f, 0.f, 3.4e38f, -1e-30f, 7.f};
  const double f64[3] = {1e300, -0.1, 2.0 / 3.0};
  const std::int32_t i32[4] = {-2147483647 - 1, 0, 1, 2147483647};
  const std::int64_t i64[2] = {-(std::int64_t{1} << 62), std::int64_t{1} << 40};
  const bool b[3] = {true, false, true};

  NpyArray a = round_trip(NpyArray::from_float32({2, 3}, f32));
  CHECK(a.dtype == DType::float32);
  CHECK(a.shape == std::vector<std::int64_t>{2, 3});
  CHECK(a.to_float32() == std::vector<float>(f32, f32 + 6));

  a = round_trip(NpyArray::from_float64({3}, f64));
  CHECK(a.dtype_name() == "<f8");
  CHECK(a.to_float64() == std::vector<double>(f64, f64 + 3));

  a = round_trip(NpyArray::from_int32({2, 2}, i32));
  CHECK(a.dtype_name() == "<i4");
  CHECK(a.to_int64() == std::vector<std::int64_t>(i32, i32 + 4));

  a = round_trip(NpyArray::from_int64({2}, i64));
  CHECK(a.dtype_name() == "<i8");
  CHECK(a.to_int64() == std::vector<std::int64_t>(i64, i64 + 2));
  CHECK(a.to_float64()[1] == 1099511627776.0);

  a = round_trip(NpyArray::from_bool({3}, b));
  CHECK(a.dtype_name() == "|b1");
  CHECK(a.to_int64() == std::vector<std::int64_t>{1, 0, 1});

  double scalar = 20.0;
  a = round_trip(NpyArray::from_float64({}, &scalar));
  CHECK(a.shape.empty());
  CHECK(a.size() == 1);
  CHECK(a.to_float64() == std::vector<double>{20.0});

  a = round_trip(NpyArray::from_float32({0, 22, 3}, nullptr));
  CHECK(a.size() == 0);
  CHECK(a.shape == std::vector<std::int64_t>{0, 22, 3});
}

TEST_CASE("npy round trips unicode with non-ASCII text", "[npy]") {
  std::vector<std::string> texts = {"a person walks forward", "naïve café", "人が歩く", "🚶 emoji", ""};
  NpyArray a = NpyArray::from_strings({5}, texts);
  CHECK(a.dtype_name() == "<U22");
  NpyArray b = round_trip(a);
  CHECK(b.dtype == DType::unicode);
  CHECK(b.unicode_chars == 22);
  CHECK(b.to_strings() == texts);
  // UTF-32LE code units: '人' is U+4EBA
  std::uint32_t cp;
  std::memcpy(&cp, b.data.data() + 2 * b.item_bytes(), 4);
  CHECK(cp == 0x4EBA);
  std::memcpy(&cp, b.data.data() + 3 * b.item_bytes(), 4);
  CHECK(cp == 0x1F6B6);

  NpyArray grid = round_trip(NpyArray::from_strings({2, 2}, {"x", "ÿ", "", "zz"}));
  CHECK(grid.shape == std::vector<std::int64_t>{2, 2});
  CHECK(grid.to_strings() == std::vector<std::string>{"x", "ÿ", "", "zz"});
  CHECK_THROWS_AS(grid.to_float32(), std::invalid_argument);
}

TEST_CASE("npy writes numpy's header layout", "[npy]") {
  // Byte for byte what numpy 1.24's np.save writes: 21-digit growth room for the first axis, then
  // spaces and '\n' to a multiple of 64.
  const float v[6] = {};
  std::vector<std::uint8_t> bytes = unihm::serialize_npy(NpyArray::from_float32({2, 3}, v));
  REQUIRE(bytes.size() == 128 + 24);
  CHECK(bytes[6] == 1);
  CHECK(bytes[8] == 118);
  CHECK(bytes[9] == 0);
  std::string header(bytes.begin() + 10, bytes.begin() + 128);
  CHECK(header.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }  ", 0) == 0);
  CHECK(header.find_first_not_of(' ', 60) == header.size() - 1);
  CHECK(header.back() == '\n');
  const double d = 0;
  std::vector<std::uint8_t> scalar = unihm::serialize_npy(NpyArray::from_float64({}, &d));
  CHECK(scalar.size() == 128 + 8);
  std::vector<std::uint8_t> one = unihm::serialize_npy(NpyArray::from_float32({6}, v));
  CHECK(std::string(one.begin() + 10, one.begin() + 64).find("'shape': (6,)") != std::string::npos);
}

TEST_CASE("npy accepts native byte-order marks and format versions 2 and 3", "[npy]") {
  for (int major : {1, 2, 3}) {
    auto bytes = handmade("{'descr': '=f8', 'fortran_order': False, 'shape': (2,), }", 16, major);
    NpyArray a = unihm::parse_npy(bytes.data(), bytes.size(), "f", "k");
    CHECK(a.dtype == DType::float64);
    CHECK(a.to_float64() == std::vector<double>{0.0, 0.0});
  }
  auto b = handmade("{\"descr\": \"|b1\", \"shape\": (3,), \"fortran_order\": False}", 3);
  CHECK(unihm::parse_npy(b.data(), b.size(), "f", "k").dtype == DType::boolean);
  auto s = handmade("{'descr':'<i8','fortran_order':False,'shape':()}", 8);
  CHECK(unihm::parse_npy(s.data(), s.size(), "f", "k").size() == 1);
}

TEST_CASE("npy rejects what it cannot read, naming file and key", "[npy]") {
  check_names_file_and_key(
      parse_error(handmade("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8)), "big-endian");
  check_names_file_and_key(
      parse_error(handmade("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", 16)), "Fortran");
  check_names_file_and_key(
      parse_error(handmade("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", 16)), "object");
  for (const char* descr : {"|u1", "<c8", "<f2", "|S5", "<u4", "<M8[s]"})
    check_names_file_and_key(
        parse_error(
            handmade(std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (1,), }", 8)),
        "not supported");
  check_names_file_and_key(
      parse_error(handmade("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", 4)),
      "structured");

  auto truncated = handmade("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3), }", 40);
  check_names_file_and_key(parse_error(truncated), "truncated");
  auto longer = handmade("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3), }", 52);
  check_names_file_and_key(parse_error(longer), "trailing");

  auto good = handmade("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3), }", 48);
  check_names_file_and_key(parse_error(std::vector<std::uint8_t>(good.begin(), good.begin() + 40)),
                           "truncated .npy header");
  check_names_file_and_key(parse_error(std::vector<std::uint8_t>(good.begin(), good.begin() + 9)),
                           "truncated .npy header");
  auto magic = good;
  magic[1] = 'X';
  check_names_file_and_key(parse_error(magic), "magic");
  auto version = good;
  version[6] = 4;
  check_names_file_and_key(parse_error(version), "version");
  check_names_file_and_key(parse_error(handmade("{'descr': '<f4', 'shape': (1,), }", 4)), "bad .npy header");
  check_names_file_and_key(
      parse_error(handmade("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (1,), }", 4)),
      "bad .npy header");
  check_names_file_and_key(
      parse_error(handmade("{'descr': '<f4', 'fortran_order': False, 'shape': (-1,), }", 4)),
      "bad .npy header");
  check_names_file_and_key(parse_error(handmade("not a dict at all", 4)), "bad .npy header");
}

TEST_CASE("save_npy and load_npy go through a file atomically", "[npy]") {
  fs::path dir = temp_dir() / "save";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double v[4] = {1, 2, 3, 4};
  std::string path = (dir / "vals.npy").string();
  unihm::save_npy(path, NpyArray::from_float64({2, 2}, v));
  unihm::save_npy(path, NpyArray::from_float64({4}, v));  // overwrite
  NpyArray a = unihm::load_npy(path);
  CHECK(a.shape == std::vector<std::int64_t>{4});
  CHECK(a.to_float64() == std::vector<double>(v, v + 4));
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);  // no temp left

  std::string nowhere = (dir / "missing_folder" / "x.npy").string();
  CHECK_THROWS_AS(unihm::save_npy(nowhere, a), InputError);
  CHECK(!fs::exists(dir / "missing_folder"));

  try {
    unihm::load_npy((dir / "absent.npy").string());
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("absent.npy") != std::string::npos);
  }
  std::ofstream(dir / "garbage.npy", std::ios::binary) << "\x93NUMPY\x01";
  try {
    unihm::load_npy((dir / "garbage.npy").string());
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("garbage.npy: key 'garbage'") != std::string::npos);
  }
  fs::remove_all(dir);
}
