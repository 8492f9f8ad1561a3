// Shared pieces of the joint-file adapters: see joint_sequences.hpp.
#include "baselines/joint_sequences.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/input_error.hpp"
#include "io/npy.hpp"

namespace fs = std::filesystem;

namespace unihm::baselines {
namespace {
std::string shape_text(const std::vector<std::int64_t>& shape) {
  if (shape.size() == 1) return fmt::format("({},)", shape[0]);
  return fmt::format("({})", fmt::join(shape, ", "));
}

std::string strip(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}
}  // namespace

std::vector<float> load_joint_npy(const std::string& path, bool leading_one, std::int64_t& frames, int joint_count) {
  NpyArray a = load_npy(path);
  const std::string expected = fmt::format(leading_one ? "(1, T, {}, 3)" : "(T, {}, 3)", joint_count);
  if (!a.is_floating())
    throw InputError(path, "<npy>", fmt::format("wrong dtype: expected float32 or float64 xyz joints {}, got {}",
                                                expected, a.dtype_name()));
  std::vector<std::int64_t> s = a.shape;
  bool ok = false;
  if (leading_one) {
    ok = s.size() == 4 && s[0] == 1 && s[2] == joint_count && s[3] == 3;
    if (ok) s.erase(s.begin());
  } else {
    ok = s.size() == 3 && s[1] == joint_count && s[2] == 3;
  }
  if (!ok) {
    const bool kit = s.size() >= 3 && s[s.size() - 2] == kKitJoints && joint_count == kNumJoints;
    throw InputError(path, "<npy>",
                     fmt::format("wrong shape: expected {} xyz joints, got {}{}", expected, shape_text(a.shape),
                                 kit ? " (21 joints per frame: KIT-ML's skeleton; convert KIT-ML folders with "
                                       "--from humanml3d and score them with --dataset kit)"
                                     : ""));
  }
  frames = s[0];
  if (frames < 1) throw InputError(path, "<npy>", "no frames (T = 0)");
  std::vector<float> joints = a.to_float32();
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (!std::isfinite(joints[i]))
      throw InputError(path, "<npy>",
                       fmt::format("non-finite value at frame {}, joint {}", i / (joint_count * 3),
                                   (i / 3) % joint_count));
  return joints;
}

std::vector<std::string> read_all_lines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the text file");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(strip(line));
  return lines;
}

std::vector<std::string> read_text_lines(const std::string& path) {
  std::vector<std::string> lines = read_all_lines(path);
  lines.erase(std::remove(lines.begin(), lines.end(), std::string()), lines.end());
  return lines;
}

std::vector<std::string> list_files(const std::string& folder, const std::string& suffix) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder, "", "not a folder (or it does not exist)");
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file(ec)) continue;
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(entry.path().string());
  }
  if (ec) throw InputError(folder, "", "cannot list the folder: " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw InputError(folder, "", fmt::format("no '*{}' files in the folder", suffix));
  return out;
}

NamedCaptions read_named_captions(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the captions file");
  NamedCaptions out;
  std::string line;
  std::int64_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (strip(line).empty()) continue;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    auto tab = line.find('\t');
    if (tab == std::string::npos)
      throw InputError(path, fmt::format("line {}", number), "expected 'name<TAB>caption'");
    std::string name = strip(line.substr(0, tab)), caption = strip(line.substr(tab + 1));
    if (name.empty() || caption.empty())
      throw InputError(path, fmt::format("line {}", number), "empty name or caption in 'name<TAB>caption'");
    out.names.push_back(name);
    out.captions.push_back(caption);
  }
  return out;
}

std::int64_t attach_captions(std::vector<JointSequence>& sequences, const std::vector<std::string>& names,
                             const std::string& folder, const std::string& captions_file) {
  if (!captions_file.empty()) {
    NamedCaptions named = read_named_captions(captions_file);
    std::int64_t skipped = 0;
    for (std::size_t c = 0; c < named.names.size(); ++c) {
      auto it = std::find(names.begin(), names.end(), named.names[c]);
      if (it == names.end()) {
        ++skipped;  // a motion of the split that is not in the folder
        continue;
      }
      sequences[static_cast<std::size_t>(it - names.begin())].texts.push_back(named.captions[c]);
    }
    for (std::size_t i = 0; i < names.size(); ++i)
      if (sequences[i].texts.empty())
        throw InputError(captions_file, names[i],
                         fmt::format("no caption for this motion ({} in {}; names are the file names without the "
                                     "suffix)",
                                     sequences[i].file, folder));
    return skipped;
  }
  std::vector<std::string> side(names.size());
  bool any = false;
  for (std::size_t i = 0; i < names.size(); ++i) {
    side[i] = (fs::path(folder) / (names[i] + ".txt")).string();
    std::error_code ec;
    any = any || fs::is_regular_file(side[i], ec);
  }
  if (!any) return 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::error_code ec;
    if (!fs::is_regular_file(side[i], ec))
      throw InputError(side[i], "",
                       "missing caption file: other motions of the folder have one, so every motion needs one");
    sequences[i].texts = read_text_lines(side[i]);
    if (sequences[i].texts.empty()) throw InputError(side[i], "", "the caption file is empty");
  }
  return 0;
}

MotionSet pack_joint_sequences(std::vector<JointSequence>&& sequences, double fps, const std::string& label,
                               int joints) {
  if (sequences.empty()) throw InputError(label, "", "no motions to convert");
  MotionSet set;
  set.fps = fps;
  set.num_joints = joints;
  set.skeleton = joints == kKitJoints ? "kit" : "humanml3d";
  set.num_motions = static_cast<std::int64_t>(sequences.size());
  std::size_t k = 0;
  bool grouped = true;
  for (const auto& s : sequences) {
    set.max_frames = std::max(set.max_frames, s.frames);
    k = std::max(k, s.texts.size());
    grouped = grouped && s.group >= 0;
  }
  const std::size_t frame_size = static_cast<std::size_t>(joints) * 3;
  set.joints.assign(static_cast<std::size_t>(set.num_motions * set.max_frames) * frame_size, 0.0f);
  for (std::int64_t i = 0; i < set.num_motions; ++i) {
    auto& s = sequences[static_cast<std::size_t>(i)];
    std::copy(s.joints.begin(), s.joints.end(), set.frame(i, 0));
    set.lengths.push_back(s.frames);
    if (k > 0) {
      s.texts.resize(k);
      set.texts.push_back(std::move(s.texts));
    }
    if (grouped) set.group.push_back(s.group);
    std::vector<float>().swap(s.joints);
  }
  validate_motion_set(set, label);
  return set;
}

}  // namespace unihm::baselines
