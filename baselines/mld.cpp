// MLD demo.py sample folders -> motion set (layouts in mld.hpp).
#include "baselines/mld.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <tuple>

#include "baselines/joint_sequences.hpp"
#include "io/input_error.hpp"
#include "io/npy.hpp"

namespace fs = std::filesystem;

namespace unihm::baselines {
namespace {

// One per-sample file, with its place in MLD's index.
struct Item {
  std::string path, stem, task;
  std::int64_t batch = 0, index = 0, rep = 0;
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// <task>_<len>_all.npy (N, R, T, 22, 3) and its caption file: items n * R + r, group n.
void read_all_file(const std::string& path, std::vector<JointSequence>& out, std::int64_t& groups) {
  NpyArray a = load_npy(path);
  const auto& s = a.shape;
  if (!a.is_floating() || s.size() != 5 || s[3] != kNumJoints || s[4] != 3 || s[0] < 1 || s[1] < 1 || s[2] < 1)
    throw InputError(path, "<npy>",
                     fmt::format("expected MLD's --allinone float (N, R, T, 22, 3), got {} with {} dims", a.dtype_name(),
                                 s.size()));
  const std::int64_t n = s[0], r = s[1], t = s[2], frame = kNumJoints * 3;
  const std::vector<float> v = a.to_float32();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw InputError(path, "<npy>", fmt::format("non-finite value at element {}", i));
  std::vector<std::string> lines;
  const std::string txt = path.substr(0, path.size() - 4) + ".txt";
  std::error_code ec;
  if (fs::is_regular_file(txt, ec)) {
    lines = read_text_lines(txt);
    if (static_cast<std::int64_t>(lines.size()) != n * r)
      throw InputError(txt, "", fmt::format("{} caption lines, expected N x R = {} x {} (demo.py writes one per motion "
                                            "and repetition)", lines.size(), n, r));
  }
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t k = 0; k < r; ++k) {
      JointSequence q;
      q.file = path;
      q.frames = t;
      q.joints.assign(v.begin() + (i * r + k) * t * frame, v.begin() + (i * r + k + 1) * t * frame);
      q.group = groups + i;
      if (!lines.empty()) q.texts = {lines[static_cast<std::size_t>(i)]};  // repetition 0's line of sample i
      out.push_back(std::move(q));
    }
  groups += n;
}

// MLD's per-sample names; false when a name is not one of them.
bool parse_item(const std::string& path, Item& it) {
  static const std::regex batch(R"((.+)_(\d+)_batch(\d+)_(\d+)(?:_(\d+))?)"), random(R"((.+)_(\d+)_(\d+))");
  it.path = path;
  it.stem = fs::path(path).stem().string();
  std::smatch m;
  try {
    if (std::regex_match(it.stem, m, batch)) {
      it.task = m[1];
      it.batch = std::stoll(m[3]);
      it.index = std::stoll(m[4]);
      it.rep = m[5].matched ? std::stoll(m[5]) : 0;
      return true;
    }
    if (std::regex_match(it.stem, m, random)) {
      it.task = m[1];
      it.index = std::stoll(m[3]);
      return true;
    }
  } catch (const std::out_of_range&) {
  }
  return false;
}

}  // namespace

MotionSet convert_mld(const std::string& folder, const std::string& captions_file, std::string* note) {
  std::vector<JointSequence> sequences;
  std::int64_t skipped_files = 0, skipped_captions = 0;
  std::vector<std::string> all_files, files;
  std::error_code ec;
  if (fs::is_regular_file(folder, ec) && ends_with(folder, "_all.npy")) {
    all_files.push_back(folder);
  } else {
    for (const auto& p : list_files(folder, ".npy")) (ends_with(p, "_all.npy") ? all_files : files).push_back(p);
  }
  if (!all_files.empty()) {
    if (!captions_file.empty())
      throw InputError(captions_file, "", "--allinone output carries its own captions (<task>_<len>_all.txt)");
    std::int64_t groups = 0;
    for (const auto& p : all_files) read_all_file(p, sequences, groups);
    skipped_files = static_cast<std::int64_t>(files.size());
  } else {
    std::vector<Item> items;
    bool mld_names = true;
    for (const auto& p : files) {
      if (ends_with(p, "_ref.npy")) {  // the ground truth demo.py saves beside each generated motion
        ++skipped_files;
        continue;
      }
      Item it;
      mld_names = parse_item(p, it) && mld_names;
      items.push_back(std::move(it));
    }
    if (items.empty()) throw InputError(folder, "", "only ground-truth '*_ref.npy' files in the folder");
    if (mld_names)
      std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
        return std::tie(a.task, a.batch, a.index, a.rep) < std::tie(b.task, b.batch, b.index, b.rep);
      });
    const bool reps = mld_names && std::any_of(items.begin(), items.end(), [](const Item& i) { return i.rep > 0; });
    std::vector<std::string> names;
    std::int64_t group = -1;
    for (std::size_t i = 0; i < items.size(); ++i) {
      JointSequence s;
      s.file = items[i].path;
      s.joints = load_joint_npy(items[i].path, /*leading_one=*/false, s.frames);
      if (reps) {
        const bool same = i > 0 && std::tie(items[i].task, items[i].batch, items[i].index) ==
                                       std::tie(items[i - 1].task, items[i - 1].batch, items[i - 1].index);
        s.group = same ? group : ++group;
      }
      names.push_back(items[i].stem);
      sequences.push_back(std::move(s));
    }
    skipped_captions = attach_captions(sequences, names, fs::path(folder).string(), captions_file);
  }
  if (note) {
    std::vector<std::string> parts;
    if (skipped_files > 0)
      parts.push_back(fmt::format("{} files skipped ({})", skipped_files,
                                  all_files.empty() ? "ground-truth _ref.npy" : "per-sample copies of the _all.npy run"));
    if (skipped_captions > 0) parts.push_back(fmt::format("{} caption lines naming no motion skipped", skipped_captions));
    *note = fmt::format("{}", fmt::join(parts, "; "));
  }
  return pack_joint_sequences(std::move(sequences), 20.0, folder);
}

}  // namespace unihm::baselines
