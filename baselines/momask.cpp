// MoMask joints/<k>/sample{k}_repeat{r}_len{L}.npy tree -> motion set (layout in momask.hpp).
#include "baselines/momask.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <tuple>

#include "baselines/joint_sequences.hpp"
#include "io/input_error.hpp"

namespace fs = std::filesystem;

namespace unihm::baselines {
namespace {

struct Entry {
  std::int64_t k, r, len;
  std::string path;
};

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The .npy files of `folder` and of its numbered subfolders (gen_t2m.py's joints/<k>/), with the
// subfolder number (-1 for files directly in `folder`).
std::vector<std::pair<std::string, std::int64_t>> momask_files(const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder, "", "not a folder (or it does not exist)");
  if (fs::is_directory(fs::path(folder) / "joints", ec)) return momask_files((fs::path(folder) / "joints").string());
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory(ec) && all_digits(name)) {
      for (const auto& f : fs::directory_iterator(e.path(), ec))
        if (f.is_regular_file(ec) && f.path().extension() == ".npy") out.emplace_back(f.path().string(), std::stoll(name));
    } else if (e.is_regular_file(ec) && e.path().extension() == ".npy") {
      out.emplace_back(e.path().string(), -1);
    }
  }
  if (ec) throw InputError(folder, "", "cannot list the folder: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

// gen_t2m.py: for line in f.readlines(): prompt_list.append(line.split('#')[0]).
std::vector<std::string> read_prompts(const std::string& path) {
  std::vector<std::string> prompts = read_all_lines(path);
  for (auto& p : prompts) {
    p = p.substr(0, p.find('#'));
    p = p.substr(0, p.find_last_not_of(" \t") + 1);
  }
  return prompts;
}

}  // namespace

MotionSet convert_momask(const std::string& folder, const std::string& prompts_file, bool ik) {
  static const std::regex pattern(R"(sample(\d+)_repeat(\d+)_len(\d+)(_ik)?\.npy)");
  std::vector<Entry> entries;
  for (const auto& [path, sub] : momask_files(folder)) {
    const std::string name = fs::path(path).filename().string();
    std::smatch m;
    if (!std::regex_match(name, m, pattern))
      throw InputError(path, "",
                       "not a MoMask output name: expected sample{k}_repeat{r}_len{L}.npy or "
                       "sample{k}_repeat{r}_len{L}_ik.npy");
    if (m[4].matched != ik) continue;
    try {
      entries.push_back({std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3]), path});
    } catch (const std::out_of_range&) {
      throw InputError(path, "", "a number in the file name is out of range");
    }
    if (sub >= 0 && sub != entries.back().k)
      throw InputError(path, "", fmt::format("sample {} in subfolder {} (gen_t2m.py writes sample k into joints/k/)",
                                             entries.back().k, sub));
  }
  if (entries.empty())
    throw InputError(folder, "", fmt::format("no MoMask '{}' files in the folder or its numbered subfolders",
                                             ik ? "sample{k}_repeat{r}_len{L}_ik.npy" : "sample{k}_repeat{r}_len{L}.npy"));
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return std::tie(a.k, a.r) < std::tie(b.k, b.r); });
  for (std::size_t i = 1; i < entries.size(); ++i)
    if (entries[i].k == entries[i - 1].k && entries[i].r == entries[i - 1].r)
      throw InputError(entries[i].path, "",
                       fmt::format("sample {} repeat {} appears twice (also {})", entries[i].k, entries[i].r,
                                   entries[i - 1].path));

  const std::vector<std::string> prompts = prompts_file.empty() ? std::vector<std::string>() : read_prompts(prompts_file);
  std::vector<JointSequence> sequences;
  for (const auto& e : entries) {
    JointSequence s;
    s.file = e.path;
    s.joints = load_joint_npy(e.path, /*leading_one=*/false, s.frames);
    if (s.frames != e.len)
      throw InputError(e.path, "<npy>",
                       fmt::format("the array has {} frames but the file name says len{}", s.frames, e.len));
    s.group = e.k;
    if (!prompts_file.empty()) {
      if (e.k >= static_cast<std::int64_t>(prompts.size()))
        throw InputError(prompts_file, "",
                         fmt::format("{} prompt lines, but {} is sample {}", prompts.size(), e.path, e.k));
      if (prompts[static_cast<std::size_t>(e.k)].empty())
        throw InputError(prompts_file, fmt::format("line {}", e.k + 1),
                         fmt::format("blank prompt, but {} is sample {}", e.path, e.k));
      s.texts = {prompts[static_cast<std::size_t>(e.k)]};
    }
    sequences.push_back(std::move(s));
  }
  return pack_joint_sequences(std::move(sequences), 20.0, folder);
}

}  // namespace unihm::baselines
