#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>
#include <zip.h>

#include "io/input_error.hpp"
#include "io/npz.hpp"

namespace fs = std::filesystem;
using unihm::InputError;
using unihm::NpyArray;
using unihm::NpzArchive;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("unihm_test_npz_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

NpzArchive sample_archive() {
  std::vector<float> joints(2 * 4 * 22 * 3);
  for (std::size_t i = 0; i < joints.size(); ++i) joints[i] = 0.01f * static_cast<float>(i);
  const std::int64_t lengths[2] = {4, 3};
  const double fps = 20.0;
  NpzArchive a;
  a["joints"] = NpyArray::from_float32({2, 4, 22, 3}, joints.data());
  a["lengths"] = NpyArray::from_int64({2}, lengths);
  a["fps"] = NpyArray::from_float64({}, &fps);
  a["texts"] = NpyArray::from_strings({2, 2}, {"walk", "marche à pied", "跳ぶ", "jump"});
  return a;
}

void check_same(const NpzArchive& a, const NpzArchive& b) {
  REQUIRE(a.size() == b.size());
  for (const auto& [key, array] : a) {
    INFO(key);
    REQUIRE(b.count(key));
    CHECK(b.at(key).dtype == array.dtype);
    CHECK(b.at(key).shape == array.shape);
    CHECK(b.at(key).unicode_chars == array.unicode_chars);
    CHECK(b.at(key).data == array.data);
  }
}

std::string load_error(const std::string& path) {
  try {
    unihm::load_npz(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A zip with one member `name` holding `content` (not through save_npz, to plant bad members).
void write_raw_zip(const fs::path& path, const std::string& name, const std::string& content) {
  int err = 0;
  zip_t* z = zip_open(path.string().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  REQUIRE(z != nullptr);
  zip_source_t* src = zip_source_buffer(z, content.data(), content.size(), 0);
  REQUIRE(zip_file_add(z, name.c_str(), src, 0) >= 0);
  REQUIRE(zip_close(z) == 0);
}

}  // namespace

TEST_CASE("npz round trips stored and deflated archives", "[npz]") {
  fs::path dir = fresh_dir("round_trip");
  NpzArchive a = sample_archive();
  for (bool compress : {true, false}) {
    std::string path = (dir / (compress ? "deflated.npz" : "stored.npz")).string();
    unihm::save_npz(path, a, compress);
    check_same(a, unihm::load_npz(path));
  }
  // Deflate shrinks this smooth data; store does not.
  CHECK(fs::file_size(dir / "deflated.npz") < fs::file_size(dir / "stored.npz"));
  unihm::save_npz((dir / "empty.npz").string(), {});
  CHECK(unihm::load_npz((dir / "empty.npz").string()).empty());
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 3);  // no temp files
}

TEST_CASE("npz member names map to keys without the .npy suffix", "[npz]") {
  fs::path dir = fresh_dir("names");
  NpzArchive a = sample_archive();
  unihm::save_npz((dir / "a.npz").string(), a);
  int err = 0;
  zip_t* z = zip_open((dir / "a.npz").string().c_str(), ZIP_RDONLY, &err);
  REQUIRE(z != nullptr);
  CHECK(zip_name_locate(z, "joints.npy", 0) >= 0);
  CHECK(zip_name_locate(z, "texts.npy", 0) >= 0);
  zip_discard(z);
}

TEST_CASE("npz rejects missing, non-zip and truncated files, naming the file", "[npz]") {
  fs::path dir = fresh_dir("reject");
  std::string missing = (dir / "nothere.npz").string();
  std::string msg = load_error(missing);
  CHECK(msg.find(missing) != std::string::npos);
  CHECK(msg.find("not found") != std::string::npos);

  write_bytes(dir / "text.npz", "this is a text file, not a zip archive\n");
  msg = load_error((dir / "text.npz").string());
  CHECK(msg.find("text.npz") != std::string::npos);
  CHECK(msg.find("not a zip") != std::string::npos);

  unihm::save_npz((dir / "whole.npz").string(), sample_archive(), false);
  std::string whole = read_bytes(dir / "whole.npz");
  for (std::size_t keep : {whole.size() / 2, whole.size() - 10, std::size_t{30}}) {
    write_bytes(dir / "cut.npz", whole.substr(0, keep));
    msg = load_error((dir / "cut.npz").string());
    INFO(keep << ": " << msg);
    CHECK(msg.find("cut.npz") != std::string::npos);
  }
  msg = load_error(dir.string());
  CHECK(msg.find("folder") != std::string::npos);
}

TEST_CASE("npz rejects a corrupt or invalid member, naming file and key", "[npz]") {
  fs::path dir = fresh_dir("member");
  write_raw_zip(dir / "bad_member.npz", "joints.npy", "definitely not npy bytes");
  std::string msg = load_error((dir / "bad_member.npz").string());
  INFO(msg);
  CHECK(msg.find("bad_member.npz") != std::string::npos);
  CHECK(msg.find("key 'joints'") != std::string::npos);

  // Flip a byte inside a stored member's data: the CRC check catches it.
  unihm::save_npz((dir / "crc.npz").string(), sample_archive(), false);
  std::string bytes = read_bytes(dir / "crc.npz");
  std::size_t at = bytes.find("'<f4'");  // the joints member's header; its data follows
  REQUIRE(at != std::string::npos);
  bytes[at + 100] ^= 0x55;
  write_bytes(dir / "crc.npz", bytes);
  msg = load_error((dir / "crc.npz").string());
  INFO(msg);
  CHECK(msg.find("crc.npz") != std::string::npos);
  CHECK(msg.find("key 'joints'") != std::string::npos);
}

TEST_CASE("save_npz leaves nothing behind when it cannot write", "[npz]") {
  fs::path dir = fresh_dir("unwritable");
  std::string target = (dir / "no_such_folder" / "out.npz").string();
  CHECK_THROWS_AS(unihm::save_npz(target, sample_archive()), InputError);
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 0);
}
