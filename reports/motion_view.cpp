#include "reports/motion_view.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "io/input_error.hpp"
#include "io/mesh_io.hpp"
#include "io/scene_grid_io.hpp"
#include "reports/html_report.hpp"

namespace unihm {

namespace {
namespace fs = std::filesystem;

constexpr std::size_t kMaxFaces = 4000;    // wireframe cost per frame in the browser
constexpr std::size_t kMaxVoxels = 6000;

// The string value of extras[key][i], or "".
std::string extra_string(const MotionSet& set, const std::string& key, std::int64_t i) {
  auto it = set.extras.find(key);
  if (it == set.extras.end()) return "";
  const auto values = it->second.to_strings();
  return i < static_cast<std::int64_t>(values.size()) ? values[i] : "";
}

std::vector<float> extra_floats(const MotionSet& set, const std::string& key) {
  auto it = set.extras.find(key);
  return it == set.extras.end() ? std::vector<float>{} : it->second.to_float32();
}

std::string existing_file(const std::string& dir, const std::string& name, std::initializer_list<const char*> exts,
                          const std::string& key, const MotionSet& set, std::int64_t i) {
  for (const char* ext : exts) {
    const fs::path p = fs::path(dir) / (name + ext);
    if (fs::exists(p)) return p.string();
  }
  throw InputError(set.source, key, fmt::format("names '{}' but {} has no {}.obj/.ply/.npy", name, dir, name), i);
}

void add_object(ViewedMotion& v, const MotionSet& set, std::int64_t i, const std::string& name, const ViewAssets& a) {
  const TriangleMesh mesh = load_mesh(existing_file(a.objects_dir, name, {".obj", ".ply"}, "object_name", set, i));
  for (Eigen::Index r = 0; r < mesh.vertices.rows(); ++r)
    for (int c = 0; c < 3; ++c) v.object_vertices.push_back(static_cast<float>(mesh.vertices(r, c)));
  const std::size_t faces = static_cast<std::size_t>(mesh.faces.rows());
  const std::size_t step = std::max<std::size_t>(1, (faces + kMaxFaces - 1) / kMaxFaces);
  for (std::size_t f = 0; f < faces; f += step)
    for (int c = 0; c < 3; ++c) v.object_faces.push_back(static_cast<std::int32_t>(mesh.faces(f, c)));
  const auto trans = extra_floats(set, "object_trans"), rot = extra_floats(set, "object_rot");
  const auto scales = extra_floats(set, "object_scale");
  const float s = scales.empty() ? 1.0f : scales[i];
  for (std::int64_t f = 0; f < v.frames; ++f) {
    const std::size_t at = static_cast<std::size_t>(i * set.max_frames + f);
    for (int k = 0; k < 9; ++k) v.object_pose.push_back(rot.empty() ? (k % 4 == 0 ? s : 0.0f) : s * rot[at * 9 + k]);
    for (int k = 0; k < 3; ++k) v.object_pose.push_back(trans.empty() ? 0.0f : trans[at * 3 + k]);
  }
}

void add_scene(ViewedMotion& v, const MotionSet& set, std::int64_t i, const std::string& name, const ViewAssets& a) {
  const OccupancyGrid g = load_occupancy_grid(existing_file(a.scenes_dir, name, {".npy"}, "scene_name", set, i));
  std::size_t occupied = 0;
  for (auto d : g.data) occupied += d != 0;
  const std::size_t step = std::max<std::size_t>(1, (occupied + kMaxVoxels - 1) / kMaxVoxels);
  std::size_t seen = 0;
  for (std::int64_t x = 0; x < g.dims[0]; ++x)
    for (std::int64_t y = 0; y < g.dims[1]; ++y)
      for (std::int64_t z = 0; z < g.dims[2]; ++z) {
        if (!g.occupied_voxel(x, y, z) || seen++ % step != 0) continue;
        for (int c = 0; c < 3; ++c)
          v.voxel_centres.push_back(g.min_corner[c] + g.voxel_size * (static_cast<float>(c == 0 ? x : c == 1 ? y : z) + 0.5f));
      }
  v.voxel_size = g.voxel_size * static_cast<float>(step > 1 ? std::cbrt(static_cast<double>(step)) : 1.0);
}

template <typename T>
void write_numbers(std::string& out, const std::vector<T>& values, const char* format) {
  out += '[';
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (k) out += ',';
    out += fmt::format(fmt::runtime(format), values[k]);
  }
  out += ']';
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c == '<') out += "\\u003c";  // never closes the <script>
    else if (c < 0x20) out += fmt::format("\\u{:04x}", c);
    else out += static_cast<char>(c);
  }
  return out + "\"";
}

std::string motions_json(const std::vector<ViewedMotion>& motions) {
  std::string out = "[";
  for (std::size_t m = 0; m < motions.size(); ++m) {
    const auto& v = motions[m];
    if (m) out += ',';
    out += fmt::format("{{\"label\":{},\"fps\":{},\"frames\":{},\"joints_per_frame\":{},\"joints\":", json_string(v.label),
                       v.fps, v.frames, v.num_joints);
    write_numbers(out, v.joints, "{:.3f}");
    out += ",\"object_vertices\":";
    write_numbers(out, v.object_vertices, "{:.4f}");
    out += ",\"object_faces\":";
    write_numbers(out, v.object_faces, "{}");
    out += ",\"object_pose\":";
    write_numbers(out, v.object_pose, "{:.4f}");
    out += ",\"voxels\":";
    write_numbers(out, v.voxel_centres, "{:.3f}");
    out += fmt::format(",\"voxel_size\":{:.4f}}}", v.voxel_size);
  }
  return out + "]";
}

const char* kViewScript = R"JS(
(function () {
  var root = document.getElementById(VIEW_ID), data = VIEW_DATA;
  var PARENTS = {22: [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19],
                 21: [-1, 0, 1, 2, 3, 3, 5, 6, 3, 8, 9, 0, 11, 12, 13, 14, 0, 16, 17, 18, 19]};
  var LEFT = {22: [1, 4, 7, 10, 13, 16, 18, 20], 21: [5, 6, 7, 11, 12, 13, 14, 15]};
  var SPINE = {22: [3, 6, 9, 12, 15], 21: [1, 2, 3, 4]}, HEAD = {22: 15, 21: 4};
  var play = root.querySelector('.uv-play'), scrub = root.querySelector('.uv-scrub');
  var speed = root.querySelector('.uv-speed'), clock = root.querySelector('.uv-time');
  var canvases = root.querySelectorAll('canvas');
  var longest = 1, playing = true, t = 0, last = null, azimuth = 0.6, elevation = 0.5;
  data.forEach(function (m) { longest = Math.max(longest, m.frames); });
  var fps = data.length ? data[0].fps : 20;
  scrub.max = longest - 1;
  data.forEach(function (m) {  // framing: the whole trajectory stays in view
    var lo = [1e9, 1e9, 1e9], hi = [-1e9, -1e9, -1e9], J = m.joints_per_frame;
    for (var k = 0; k < m.frames * J; k++)
      for (var c = 0; c < 3; c++) { var x = m.joints[3 * k + c]; lo[c] = Math.min(lo[c], x); hi[c] = Math.max(hi[c], x); }
    m.centre = [(lo[0] + hi[0]) / 2, Math.max(0.9, (lo[1] + hi[1]) / 2), (lo[2] + hi[2]) / 2];
    m.radius = Math.max(1.2, 0.6 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
  });
  function projector(m, w, h) {
    var ca = Math.cos(azimuth), sa = Math.sin(azimuth), ce = Math.cos(elevation), se = Math.sin(elevation);
    var dist = 2.8 * m.radius, f = 0.5 * Math.min(w, h) * dist / m.radius * 0.8;
    return function (x, y, z) {
      x -= m.centre[0]; y -= m.centre[1]; z -= m.centre[2];
      var x1 = ca * x - sa * z, z1 = sa * x + ca * z;
      var y2 = ce * y - se * z1, z2 = se * y + ce * z1;
      var d = dist + z2;
      return [w / 2 + f * x1 / d, h / 2 - f * y2 / d];
    };
  }
  function segment(g, a, b) { g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke(); }
  function draw(frame) {
    data.forEach(function (m, i) {
      var cv = canvases[i], g = cv.getContext('2d'), P = projector(m, cv.width, cv.height);
      var J = m.joints_per_frame, f = Math.min(frame, m.frames - 1), q = function (k, j) {
        var o = 3 * (k * J + j); return P(m.joints[o], m.joints[o + 1], m.joints[o + 2]); };
      g.fillStyle = '#fbfbf8'; g.fillRect(0, 0, cv.width, cv.height);
      g.strokeStyle = '#d5d5cf'; g.lineWidth = 1;  // floor grid: 0.5 m, 1 m for long paths
      var step = m.radius > 5 ? 1 : 0.5, R = Math.ceil(m.radius / step) * step;
      var cx = Math.round(m.centre[0] / step) * step, cz = Math.round(m.centre[2] / step) * step;
      for (var s = -R; s <= R + 1e-6; s += step) {
        segment(g, P(cx + s, 0, cz - R), P(cx + s, 0, cz + R)); segment(g, P(cx - R, 0, cz + s), P(cx + R, 0, cz + s));
      }
      if (m.voxels.length) {
        g.fillStyle = 'rgba(120,110,100,0.35)';
        for (var v = 0; v < m.voxels.length; v += 3) {
          var p = P(m.voxels[v], m.voxels[v + 1], m.voxels[v + 2]); g.fillRect(p[0] - 1, p[1] - 1, 2, 2);
        }
      }
      g.strokeStyle = '#9db8d9'; g.lineWidth = 1;  // root path
      g.beginPath();
      for (var k = 0; k < m.frames; k++) { var r = q(k, 0); if (k) g.lineTo(r[0], r[1]); else g.moveTo(r[0], r[1]); }
      g.stroke();
      if (m.object_faces.length) {
        var T = m.object_pose.slice(12 * f, 12 * f + 12), V = m.object_vertices, W = function (a) {
          var x = V[3 * a], y = V[3 * a + 1], z = V[3 * a + 2];
          return P(T[0] * x + T[1] * y + T[2] * z + T[9], T[3] * x + T[4] * y + T[5] * z + T[10],
                   T[6] * x + T[7] * y + T[8] * z + T[11]); };
        g.strokeStyle = 'rgba(46,139,87,0.55)'; g.lineWidth = 0.7;
        for (var t3 = 0; t3 < m.object_faces.length; t3 += 3) {
          var a = W(m.object_faces[t3]), b = W(m.object_faces[t3 + 1]), c = W(m.object_faces[t3 + 2]);
          g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.lineTo(c[0], c[1]); g.closePath(); g.stroke();
        }
      }
      var parents = PARENTS[J] || [], left = LEFT[J] || [], spine = SPINE[J] || [];
      g.lineWidth = 3; g.lineCap = 'round';
      for (var j = 1; j < parents.length; j++) {
        g.strokeStyle = spine.indexOf(j) >= 0 ? '#444' : (left.indexOf(j) >= 0 ? '#3b6fb6' : '#c0392b');
        segment(g, q(f, parents[j]), q(f, j));
      }
      var head = q(f, HEAD[J] || 0);
      g.fillStyle = '#444'; g.beginPath(); g.arc(head[0], head[1], 5, 0, 2 * Math.PI); g.fill();
    });
    scrub.value = frame;
    clock.textContent = 'frame ' + frame + ' / ' + (longest - 1) + '  (' + (frame / fps).toFixed(2) + ' s)';
  }
  function tick(now) {
    if (last !== null && playing) t += (now - last) / 1000 * parseFloat(speed.value);
    last = now;
    draw(Math.floor(t * fps) % longest);
    requestAnimationFrame(tick);
  }
  play.addEventListener('click', function () { playing = !playing; play.textContent = playing ? 'Pause' : 'Play'; });
  scrub.addEventListener('input', function () { playing = false; play.textContent = 'Play'; t = scrub.value / fps; });
  var dragging = null;
  root.addEventListener('mousedown', function (e) { dragging = [e.clientX, e.clientY]; });
  window.addEventListener('mouseup', function () { dragging = null; });
  window.addEventListener('mousemove', function (e) {
    if (!dragging) return;
    azimuth += (e.clientX - dragging[0]) * 0.01;
    elevation = Math.max(-0.2, Math.min(1.4, elevation + (e.clientY - dragging[1]) * 0.01));
    dragging = [e.clientX, e.clientY];
  });
  draw(0);  // the first frame at once, before the first animation callback
  requestAnimationFrame(tick);
})();
)JS";

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}
}  // namespace

ViewedMotion viewed_motion(const MotionSet& set, std::int64_t i, const std::string& label, const ViewAssets& assets) {
  ViewedMotion v;
  v.label = label;
  if (!set.texts.empty()) v.caption = set.texts[i].empty() ? "" : set.texts[i][0];
  const auto bar = v.caption.find('#');  // HumanML3D lines: "caption#tokens#from#to"
  if (bar != std::string::npos) v.caption = v.caption.substr(0, bar);
  v.fps = set.fps;
  v.frames = set.lengths[i];
  v.joints.assign(set.frame(i, 0), set.frame(i, 0) + v.frames * kNumJoints * 3);
  const std::string object = extra_string(set, "object_name", i), scene = extra_string(set, "scene_name", i);
  if (!object.empty()) add_object(v, set, i, object, assets);
  if (!scene.empty()) add_scene(v, set, i, scene, assets);
  return v;
}

std::string motion_view_fragment(const std::vector<ViewedMotion>& motions, const std::string& id) {
  std::string out = fmt::format(
      "<div class=\"uv\" id=\"{}\">\n<div class=\"uv-controls\"><button class=\"uv-play\">Pause</button> "
      "<input class=\"uv-scrub\" type=\"range\" min=\"0\" max=\"1\" value=\"0\"> <label>speed <select "
      "class=\"uv-speed\"><option>0.25</option><option>0.5</option><option selected>1</option><option>2"
      "</option><option>4</option></select></label> <span class=\"uv-time\"></span></div>\n<div class=\"uv-panels\">\n",
      html_escape(id));
  for (const auto& m : motions)
    out += fmt::format("<figure class=\"uv-panel\"><canvas width=\"360\" height=\"360\"></canvas><figcaption><b>{}</b>"
                       "<br><span class=\"uv-caption\">{}</span></figcaption></figure>\n",
                       html_escape(m.label), html_escape(m.caption));
  out += "</div>\n</div>\n<script>";
  out += replace_all(replace_all(kViewScript, "VIEW_ID", json_string(id)), "VIEW_DATA", motions_json(motions));
  return out + "</script>\n";
}

std::string motion_view_html(const std::vector<ViewedMotion>& motions, const std::string& title) {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\n"
      "body{{font-family:system-ui,sans-serif;margin:16px;color:#222;background:#fff}}\n"
      ".uv-panels{{display:flex;flex-wrap:wrap;gap:12px}} .uv-panel{{margin:0;width:360px}}\n"
      ".uv-panel canvas{{border:1px solid #ddd;cursor:grab}} figcaption{{font-size:13px;line-height:1.35}}\n"
      ".uv-controls{{margin:8px 0;font-size:14px}} .uv-scrub{{width:320px;vertical-align:middle}}\n"
      "</style>\n</head>\n<body>\n<h1 style=\"font-size:18px\">{}</h1>\n<p style=\"font-size:13px;color:#666\">Drag to "
      "turn the view. Blue: left side, red: right side; the thin line is the root's path; grid lines every 0.5 m (1 m for long paths).</p>\n{}"
      "</body>\n</html>\n",
      html_escape(title), html_escape(title), motion_view_fragment(motions, "view"));
}

}  // namespace unihm
