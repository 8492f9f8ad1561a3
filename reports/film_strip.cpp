#include "reports/film_strip.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "io/text_file.hpp"

namespace unihm {

namespace {
const int kParents[kNumJoints] = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
const bool kLeft[kNumJoints] = {false, true, false, false, true, false, false, true, false, false, true,
                                false, false, true, false, false, true, false, true, false, true, false};
const bool kSpine[kNumJoints] = {false, false, false, true, false, false, true, false, false, true, false,
                                 false, true, false, false, true, false, false, false, false, false, false};
using Rgb = std::array<std::uint8_t, 3>;

// The viewer's camera: azimuth 0.6, elevation 0.5, the motion's whole path in view.
struct Camera {
  double cx = 0, cy = 0.9, cz = 0, radius = 1.2, ox = 0, oy = 0, size = 0;
  std::array<double, 2> operator()(double x, double y, double z) const {
    const double ca = std::cos(0.6), sa = std::sin(0.6), ce = std::cos(0.5), se = std::sin(0.5);
    x -= cx, y -= cy, z -= cz;
    const double x1 = ca * x - sa * z, z1 = sa * x + ca * z, y2 = ce * y - se * z1, z2 = se * y + ce * z1;
    const double dist = 2.8 * radius, f = 0.5 * size * dist / radius * 0.8, d = dist + z2;
    return {ox + size / 2 + f * x1 / d, oy + size / 2 - f * y2 / d};
  }
};

Camera frame_motion(const ViewedMotion& m) {
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  for (std::size_t k = 0; k < m.joints.size(); ++k) {
    lo[k % 3] = std::min(lo[k % 3], static_cast<double>(m.joints[k]));
    hi[k % 3] = std::max(hi[k % 3], static_cast<double>(m.joints[k]));
  }
  Camera c;
  c.cx = (lo[0] + hi[0]) / 2, c.cy = std::max(0.9, (lo[1] + hi[1]) / 2), c.cz = (lo[2] + hi[2]) / 2;
  c.radius = std::max(1.2, 0.6 * std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
  return c;
}

class Canvas {
 public:
  explicit Canvas(RgbImage& image) : im_(image) {}
  void disc(double x, double y, double r, Rgb colour, int x0, int y0, int x1, int y1) {
    for (int py = std::max(y0, int(y - r)); py <= std::min(y1 - 1, int(y + r + 1)); ++py)
      for (int px = std::max(x0, int(x - r)); px <= std::min(x1 - 1, int(x + r + 1)); ++px)
        if ((px - x) * (px - x) + (py - y) * (py - y) <= r * r) set(px, py, colour);
  }
  // A line of width 2r, clipped to the cell [x0, x1) x [y0, y1).
  void line(std::array<double, 2> a, std::array<double, 2> b, double r, Rgb colour, int x0, int y0, int x1, int y1) {
    const double n = std::max(1.0, std::ceil(std::hypot(b[0] - a[0], b[1] - a[1]) / std::max(0.5, r * 0.7)));
    for (double s = 0; s <= n; ++s)
      disc(a[0] + (b[0] - a[0]) * s / n, a[1] + (b[1] - a[1]) * s / n, r, colour, x0, y0, x1, y1);
  }

 private:
  void set(int x, int y, Rgb c) { std::copy(c.begin(), c.end(), im_.rgb.begin() + (std::size_t(y) * im_.width + x) * 3); }
  RgbImage& im_;
};

void draw_pose(Canvas& g, const ViewedMotion& m, std::int64_t f, Camera cam, int x0, int y0, int size) {
  cam.ox = x0, cam.oy = y0, cam.size = size;
  const int x1 = x0 + size, y1 = y0 + size;
  const double step = cam.radius > 5 ? 1.0 : 0.5, grid = std::ceil(cam.radius / step) * step;
  const double gx = std::round(cam.cx / step) * step, gz = std::round(cam.cz / step) * step;
  for (double s = -grid; s <= grid + 1e-6; s += step) {
    g.line(cam(gx + s, 0, gz - grid), cam(gx + s, 0, gz + grid), 0.5, {213, 213, 207}, x0, y0, x1, y1);
    g.line(cam(gx - grid, 0, gz + s), cam(gx + grid, 0, gz + s), 0.5, {213, 213, 207}, x0, y0, x1, y1);
  }
  const float* p = m.joints.data() + f * m.num_joints * 3;
  auto at = [&](int j) { return cam(p[3 * j], p[3 * j + 1], p[3 * j + 2]); };
  for (int j = 1; j < std::min(m.num_joints, kNumJoints); ++j) {
    const Rgb colour = kSpine[j] ? Rgb{68, 68, 68} : kLeft[j] ? Rgb{59, 111, 182} : Rgb{192, 57, 43};
    g.line(at(kParents[j]), at(j), std::max(1.2, size / 120.0), colour, x0, y0, x1, y1);
  }
  const auto head = at(15);
  g.disc(head[0], head[1], std::max(2.5, size / 60.0), {68, 68, 68}, x0, y0, x1, y1);
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

void chunk(std::vector<std::uint8_t>& out, const char* type, const std::vector<std::uint8_t>& body) {
  put_u32(out, static_cast<std::uint32_t>(body.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), body.begin(), body.end());
  put_u32(out, static_cast<std::uint32_t>(crc32(0, out.data() + start, static_cast<uInt>(out.size() - start))));
}
}  // namespace

RgbImage film_strip(const std::vector<ViewedMotion>& motions, const FilmStripOptions& o) {
  if (motions.empty()) throw std::invalid_argument("film strip: no motions");
  if (o.frames < 1 || o.cell < 32) throw std::invalid_argument("film strip: needs >= 1 frame and cells of >= 32 px");
  RgbImage im;
  im.width = o.frames * o.cell;
  im.height = static_cast<int>(motions.size()) * o.cell;
  im.rgb.assign(std::size_t(im.width) * im.height * 3, 251);
  Canvas g(im);
  for (std::size_t r = 0; r < motions.size(); ++r) {
    const Camera cam = frame_motion(motions[r]);
    for (int c = 0; c < o.frames; ++c) {
      const std::int64_t last = motions[r].frames - 1;
      const std::int64_t f = o.frames == 1 ? 0 : (last * c + (o.frames - 1) / 2) / (o.frames - 1);
      draw_pose(g, motions[r], f, cam, c * o.cell, static_cast<int>(r) * o.cell, o.cell);
    }
  }
  return im;
}

std::vector<std::uint8_t> encode_png(const RgbImage& im) {
  std::vector<std::uint8_t> raw;
  raw.reserve(std::size_t(im.height) * (im.width * 3 + 1));
  for (int y = 0; y < im.height; ++y) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), im.rgb.begin() + std::size_t(y) * im.width * 3, im.rgb.begin() + std::size_t(y + 1) * im.width * 3);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> z(size);
  if (compress2(z.data(), &size, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("PNG: zlib compression failed");
  z.resize(size);
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> header;
  put_u32(header, static_cast<std::uint32_t>(im.width));
  put_u32(header, static_cast<std::uint32_t>(im.height));
  header.insert(header.end(), {8, 2, 0, 0, 0});  // 8-bit RGB, deflate, no filter choice, no interlace
  chunk(out, "IHDR", header);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", {});
  return out;
}

void write_png(const std::string& path, const RgbImage& image) {
  const auto bytes = encode_png(image);
  write_text_atomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace unihm
