#pragma once
// A film strip for papers: one row per motion, `frames` evenly spaced poses per row, drawn with the
// viewer's camera (reports/motion_view.hpp) as stick figures on a floor grid, written as an RGB PNG
// (zlib). No text: captions go in the paper's caption.
#include <cstdint>
#include <string>
#include <vector>

#include "reports/motion_view.hpp"

namespace unihm {

struct FilmStripOptions {
  int frames = 6;    // poses per motion
  int cell = 240;    // pixels per pose (square)
};

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};

RgbImage film_strip(const std::vector<ViewedMotion>& motions, const FilmStripOptions& options);
std::vector<std::uint8_t> encode_png(const RgbImage& image);
// Written atomically (a temporary file beside `path`, renamed).
void write_png(const std::string& path, const RgbImage& image);

}  // namespace unihm
