#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include "model/safetensors.hpp"

namespace fs = std::filesystem;
using unihm::SafeDType;
using unihm::SafetensorsFile;
using unihm::WeightFileError;

namespace {

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / ("unihm_test_st_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// A file from a header text and `data_bytes` bytes (value i & 0xFF), with an explicit length field.
std::string handmade(const std::string& name, const std::string& header, std::size_t data_bytes,
                     std::int64_t length_field = -1) {
  const fs::path p = temp_dir() / name;
  std::ofstream f(p, std::ios::binary);
  const std::uint64_t n = length_field < 0 ? header.size() : static_cast<std::uint64_t>(length_field);
  for (int b = 0; b < 8; ++b) f.put(static_cast<char>((n >> (8 * b)) & 0xFF));
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (std::size_t i = 0; i < data_bytes; ++i) f.put(static_cast<char>(i & 0xFF));
  return p.string();
}

// Expects open(path) to throw a WeightFileError naming the file and containing `words`.
void expect_rejected(const std::string& path, const std::string& words,
                     const std::string& tensor = "") {
  try {
    SafetensorsFile::open(path);
    FAIL("accepted " << path);
  } catch (const WeightFileError& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(msg.find(path) != std::string::npos);
    CHECK(msg.find(words) != std::string::npos);
    if (!tensor.empty()) {
      CHECK(msg.find("'" + tensor + "'") != std::string::npos);
      CHECK(e.tensor() == tensor);
    }
  }
}

}  // namespace

TEST_CASE("safetensors round trip with metadata, f32 and f16", "[safetensors]") {
  const std::string path = (temp_dir() / "round.safetensors").string();
  std::vector<unihm::TensorToWrite> ts;
  ts.push_back({"a.weight", {2, 3}, {1, -2, 3.5f, 0.25f, 1e-3f, -7}, SafeDType::F32});
  ts.push_back({"b", {4}, {1.0f, 0.5f, -65504.0f, 3.14159f}, SafeDType::F16});
  ts.push_back({"empty", {0, 5}, {}, SafeDType::F32});
  ts.push_back({"scalar", {}, {42.0f}, SafeDType::F32});
  unihm::save_safetensors(path, ts, {{"source", "test"}, {"epoch", "28"}});
  CHECK_FALSE(fs::exists(path + ".tmp." + std::to_string(::getpid())));

  const auto f = SafetensorsFile::open(path);
  CHECK(f.names() == std::vector<std::string>{"a.weight", "b", "empty", "scalar"});
  CHECK(f.metadata().at("source") == "test");
  CHECK(f.metadata().at("epoch") == "28");
  CHECK(f.has("b"));
  CHECK_FALSE(f.has("c"));
  CHECK(f.info("a.weight").shape == std::vector<std::int64_t>{2, 3});
  CHECK(f.info("a.weight").dtype == SafeDType::F32);
  CHECK(f.to_float32("a.weight") == ts[0].values);
  const auto b = f.to_float32("b");
  CHECK(b[0] == 1.0f);
  CHECK(b[1] == 0.5f);
  CHECK(b[2] == -65504.0f);
  CHECK(b[3] == Approx(3.14159f).epsilon(1e-3));
  CHECK(f.to_float32("empty").empty());
  CHECK(f.to_float32("scalar") == std::vector<float>{42.0f});
  CHECK_NOTHROW(f.require("a.weight", {2, -1}));
  CHECK_THROWS_AS(f.require("a.weight", {3, 2}), WeightFileError);
  CHECK_THROWS_AS(f.require_rank("b", 2), WeightFileError);
  try {
    f.info("missing.tensor");
    FAIL("no throw");
  } catch (const WeightFileError& e) {
    CHECK(std::string(e.what()).find(path) != std::string::npos);
    CHECK(std::string(e.what()).find("missing.tensor") != std::string::npos);
  }
  try {
    f.require("a.weight", {3, 2});
  } catch (const WeightFileError& e) {
    CHECK(std::string(e.what()).find("(2, 3)") != std::string::npos);
    CHECK(std::string(e.what()).find("a.weight") != std::string::npos);
  }
}

TEST_CASE("safetensors half and bfloat16 conversion", "[safetensors]") {
  CHECK(unihm::half_to_float(0x3C00) == 1.0f);
  CHECK(unihm::half_to_float(0xC000) == -2.0f);
  CHECK(unihm::half_to_float(0x7BFF) == 65504.0f);
  CHECK(unihm::half_to_float(0x0001) == std::ldexp(1.0f, -24));  // smallest subnormal
  CHECK(unihm::half_to_float(0x03FF) == std::ldexp(1023.0f, -24));
  CHECK(std::isinf(unihm::half_to_float(0x7C00)));
  CHECK(std::isnan(unihm::half_to_float(0x7E00)));
  CHECK(std::signbit(unihm::half_to_float(0x8000)));
  // Every finite half survives half -> float -> half.
  for (std::uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7C00u) == 0x7C00u) continue;
    REQUIRE(unihm::float_to_half(unihm::half_to_float(static_cast<std::uint16_t>(h))) == h);
  }
  CHECK(unihm::float_to_half(1.0f + std::ldexp(1.0f, -11)) == 0x3C00);  // tie -> even
  CHECK(unihm::float_to_half(1e6f) == 0x7C00);
  CHECK(unihm::bf16_to_float(0x3F80) == 1.0f);
  CHECK(unihm::bf16_to_float(0xC0A0) == -5.0f);
  CHECK(unihm::bf16_to_float(0x4049) == Approx(3.140625f));

  // BF16 and I32/I64 tensors through the reader.
  std::string header =
      R"({"h":{"dtype":"BF16","shape":[2],"data_offsets":[0,4]},)"
      R"("i":{"dtype":"I32","shape":[2],"data_offsets":[4,12]},)"
      R"("l":{"dtype":"I64","shape":[1],"data_offsets":[12,20]}})";
  const fs::path p = temp_dir() / "bf16.safetensors";
  {
    std::ofstream f(p, std::ios::binary);
    const std::uint64_t n = header.size();
    for (int b = 0; b < 8; ++b) f.put(static_cast<char>((n >> (8 * b)) & 0xFF));
    f << header;
    const std::uint16_t bf[2] = {0x3F80, 0xC0A0};
    const std::int32_t i32[2] = {-3, 7};
    const std::int64_t i64[1] = {1234567890123LL};
    f.write(reinterpret_cast<const char*>(bf), 4);
    f.write(reinterpret_cast<const char*>(i32), 8);
    f.write(reinterpret_cast<const char*>(i64), 8);
  }
  const auto f = SafetensorsFile::open(p.string());
  CHECK(f.to_float32("h") == std::vector<float>{1.0f, -5.0f});
  CHECK(f.to_int64("i") == std::vector<std::int64_t>{-3, 7});
  CHECK(f.to_int64("l") == std::vector<std::int64_t>{1234567890123LL});
  CHECK_THROWS_AS(f.to_float32("i"), WeightFileError);
  CHECK_THROWS_AS(f.to_int64("h"), WeightFileError);
}

TEST_CASE("safetensors rejections name the file and the tensor", "[safetensors]") {
  const std::string ok = R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  SECTION("valid baseline") { CHECK_NOTHROW(SafetensorsFile::open(handmade("ok.st", ok, 8))); }
  SECTION("missing file") { expect_rejected((temp_dir() / "nope.st").string(), "cannot open"); }
  SECTION("shorter than 8 bytes") {
    const fs::path p = temp_dir() / "tiny.st";
    std::ofstream(p, std::ios::binary) << "abc";
    expect_rejected(p.string(), "truncated");
  }
  SECTION("truncated data") { expect_rejected(handmade("trunc.st", ok, 5), "truncated", "x"); }
  SECTION("header length past the end") {
    expect_rejected(handmade("hlen.st", ok, 8, 100000), "past the end of the file");
  }
  SECTION("absurd header length") {
    expect_rejected(handmade("hbig.st", ok, 8, 1ll << 40), "exceeds");
  }
  SECTION("bad JSON") {
    expect_rejected(handmade("json.st", R"({"x":{"dtype":"F32",)", 8), "not valid JSON");
  }
  SECTION("header not an object") { expect_rejected(handmade("arr.st", "[1,2]", 0), "not a JSON object"); }
  SECTION("overlapping offsets") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                          R"("y":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})";
    expect_rejected(handmade("overlap.st", h, 8), "overlaps", "y");
  }
  SECTION("gap between tensors") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                          R"("y":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})";
    expect_rejected(handmade("gap.st", h, 12), "gap", "y");
  }
  SECTION("data not starting at 0") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})";
    expect_rejected(handmade("start.st", h, 8), "gap", "x");
  }
  SECTION("trailing bytes") { expect_rejected(handmade("trail.st", ok, 12), "after the last tensor"); }
  SECTION("size mismatch") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})";
    expect_rejected(handmade("size.st", h, 8), "does not match shape", "x");
  }
  SECTION("f16 size mismatch") {
    const std::string h = R"({"x":{"dtype":"F16","shape":[2],"data_offsets":[0,8]}})";
    expect_rejected(handmade("size16.st", h, 8), "does not match shape", "x");
  }
  SECTION("unknown dtype") {
    const std::string h = R"({"x":{"dtype":"Q7","shape":[2],"data_offsets":[0,8]}})";
    expect_rejected(handmade("dtype.st", h, 8), "unknown dtype", "x");
  }
  SECTION("end before begin") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[0],"data_offsets":[8,0]}})";
    expect_rejected(handmade("rev.st", h, 8), "< begin", "x");
  }
  SECTION("negative shape") {
    const std::string h = R"({"x":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})";
    expect_rejected(handmade("neg.st", h, 8), "non-negative", "x");
  }
  SECTION("bad metadata") {
    const std::string h = R"({"__metadata__":{"a":1},"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
    expect_rejected(handmade("meta.st", h, 8), "not a string");
  }
}

TEST_CASE("safetensors writer refuses bad input and leaves nothing", "[safetensors]") {
  const std::string path = (temp_dir() / "bad_write.safetensors").string();
  std::vector<unihm::TensorToWrite> ts = {{"a", {2, 2}, {1, 2, 3}, SafeDType::F32}};
  CHECK_THROWS_AS(unihm::save_safetensors(path, ts), WeightFileError);
  ts = {{"a", {1}, {1}, SafeDType::F32}, {"a", {1}, {2}, SafeDType::F32}};
  CHECK_THROWS_AS(unihm::save_safetensors(path, ts), WeightFileError);
  ts = {{"a", {1}, {1}, SafeDType::BF16}};
  CHECK_THROWS_AS(unihm::save_safetensors(path, ts), WeightFileError);
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("safetensors writer never follows a planted link", "[safetensors]") {
  // It used to write `<path>.tmp.<pid>` with std::ofstream: a link planted under that name was followed.
  const fs::path dir = temp_dir() / "links";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path victim = dir / "victim.txt", path = dir / "w.safetensors";
  std::ofstream(victim) << "keep me";
  fs::create_symlink(victim, path.string() + ".tmp." + std::to_string(::getpid()));
  fs::create_symlink(victim, path);  // the target itself a link: replaced by the new file, not written through
  unihm::save_safetensors(path.string(), {{"x", {2}, {1.0f, 2.0f}, SafeDType::F32}});
  std::ifstream in(victim);
  const std::string kept((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(kept == "keep me");
  CHECK_FALSE(fs::is_symlink(path));
  CHECK(unihm::SafetensorsFile::open(path.string()).names() == std::vector<std::string>{"x"});
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file() && !e.is_symlink();
  CHECK(files == 2);  // victim.txt and w.safetensors: no temporary left behind
}
