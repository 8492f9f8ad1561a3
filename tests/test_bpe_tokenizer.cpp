// CLIP's BPE tokenizer on a hand-made merges list (ids worked out by hand from the byte_to_unicode
// table), its file errors, and the text-encoder factory's choice and errors.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "model/bpe_tokenizer.hpp"
#include "model/text_encoder.hpp"

using unihm::BpeTokenizer;

namespace {
// ids: printable ASCII byte b -> b - 33; with "</w>" -> 256 + b - 33; merges from 512 on.
int byte_id(char c) { return static_cast<unsigned char>(c) - 33; }
int end_id(char c) { return 256 + byte_id(c); }

BpeTokenizer hello_tokenizer() {
  return BpeTokenizer({{"h", "e"}, {"l", "l"}, {"he", "ll"}, {"hell", "o</w>"}, {"w", "o"}}, "hello merges");
}

std::string temp_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/unihm_test_bpe_" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    BpeTokenizer t(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("BPE merges by rank and maps symbols to CLIP's ids", "[bpe]") {
  const BpeTokenizer t = hello_tokenizer();
  CHECK(t.vocab_size() == 512 + 5 + 2);
  CHECK(t.sot() == 517);
  CHECK(t.eot() == 518);
  CHECK(t.encode("Hello") == std::vector<int>{515});  // h e l l o</w> -> he l l -> he ll -> hell -> hello</w>
  // "world": only w+o merges (rank 4, id 516); d is last, so d</w>.
  CHECK(t.encode("  hello\t\n WORLD ") == std::vector<int>{515, 516, byte_id('r'), byte_id('l'), end_id('d')});
  // "hell" ends in l</w>: the pair is (l, l</w>), not (l, l), so only h+e applies.
  CHECK(t.encode("hell") == std::vector<int>{512, byte_id('l'), end_id('l')});
}

TEST_CASE("BPE splits contractions, single digits and punctuation runs", "[bpe]") {
  const BpeTokenizer t = hello_tokenizer();
  CHECK(t.encode("it's") == std::vector<int>{byte_id('i'), end_id('t'), byte_id('\''), end_id('s')});
  CHECK(t.encode("42") == std::vector<int>{end_id('4'), end_id('2')});
  CHECK(t.encode("a?!") == std::vector<int>{end_id('a'), byte_id('?'), end_id('!')});
  CHECK(t.encode("<|endoftext|>x") == std::vector<int>{t.eot(), end_id('x')});
  // é = C3 A9: byte 0xC3 has id 106 + (0xC3 - 0xAE) = 127, byte 0xA9 has id 94 + (0xA9 - 0xA1) = 102.
  CHECK(t.encode("\xC3\xA9") == std::vector<int>{127, 256 + 102});
  CHECK(t.encode("\xC3\x89") == t.encode("\xC3\xA9"));  // É lowercases to é
  CHECK(t.encode("").empty());
}

TEST_CASE("BPE tokenize adds SOT/EOT, pads with 0 and truncates keeping EOT last", "[bpe]") {
  const BpeTokenizer t = hello_tokenizer();
  CHECK(t.tokenize("hello", 6) == std::vector<int>{517, 515, 518, 0, 0, 0});
  CHECK(t.tokenize("a b c d e f", 5) == std::vector<int>{517, end_id('a'), end_id('b'), end_id('c'), 518});
  CHECK(t.tokenize("x").size() == 77);
  CHECK_THROWS_AS(t.tokenize("x", 1), std::invalid_argument);
}

TEST_CASE("BPE reads a plain merges file and reports bad ones by file and line", "[bpe]") {
  const std::string good = temp_file("good.txt", "#version: 0.2\nh e\nl l\nhe ll\nhell o</w>\nw o\n\n");
  const BpeTokenizer from_file(good);
  CHECK(from_file.merges() == 5);
  CHECK(from_file.encode("hello world") == hello_tokenizer().encode("hello world"));

  CHECK_THAT(error_of("/tmp/unihm_no_such_merges.txt"), Catch::Contains("/tmp/unihm_no_such_merges.txt") &&
                                                             Catch::Contains("cannot open"));
  CHECK_THAT(error_of(temp_file("empty.txt", "")), Catch::Contains("empty"));
  CHECK_THAT(error_of(temp_file("noheader.txt", "h e\nl l\n")), Catch::Contains("line 1") && Catch::Contains("header"));
  CHECK_THAT(error_of(temp_file("bad.txt", "#version: 0.2\nh e\nl l x\n")),
             Catch::Contains("bad.txt") && Catch::Contains("line 3"));
  CHECK_THAT(error_of(temp_file("badgz.gz", std::string("\x1f\x8b\x08\x00garbage", 11))), Catch::Contains("gzip"));
}

TEST_CASE("load_text_encoder follows text.encoder and names what is wrong", "[bpe][text_encoder]") {
  using unihm::SafetensorsFile;
  const std::string path = "/tmp/unihm_test_text_encoder_kind.safetensors";
  unihm::save_safetensors(path, {{"x", {1}, {0.0f}}}, {{"text.encoder", "t5"}});
  const SafetensorsFile unknown = SafetensorsFile::open(path);
  CHECK_THROWS_WITH(unihm::load_text_encoder(unknown, ""), Catch::Contains("'t5'"));
  unihm::save_safetensors(path, {{"x", {1}, {0.0f}}}, {{"text.encoder", "clip"}});
  CHECK_THROWS_WITH(unihm::load_text_encoder(SafetensorsFile::open(path), ""), Catch::Contains("BPE merges"));
  unihm::save_safetensors(path, {{"x", {1}, {0.0f}}}, {});
  CHECK_THROWS_WITH(unihm::load_text_encoder(SafetensorsFile::open(path), ""), Catch::Contains("no text encoder"));
  unihm::save_safetensors(path, {{"x", {1}, {0.0f}}}, {{"text.encoder", "builtin"}});
  CHECK_THROWS_WITH(unihm::load_text_encoder(SafetensorsFile::open(path), ""),
                    Catch::Contains("builtin_text.token_embedding.weight"));
  std::remove(path.c_str());
}
