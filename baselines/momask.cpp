// MoMask `sample{k}_repeat{r}_len{L}.npy` folder -> motion set (layout in momask.hpp).
#include "baselines/momask.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <tuple>

#include "baselines/joint_sequences.hpp"
#include "io/input_error.hpp"

namespace unihm::baselines {

MotionSet convert_momask(const std::string& folder, const std::string& prompts_file, bool ik) {
  static const std::regex pattern(R"(sample(\d+)_repeat(\d+)_len(\d+)(_ik)?\.npy)");
  struct Entry {
    std::int64_t k, r, len;
    std::string path;
  };
  std::vector<Entry> entries;
  for (const auto& path : list_files(folder, ".npy")) {
    const std::string name = std::filesystem::path(path).filename().string();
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
  }
  if (entries.empty())
    throw InputError(folder, "", fmt::format("no MoMask '{}' files in the folder",
                                             ik ? "sample{k}_repeat{r}_len{L}_ik.npy" : "sample{k}_repeat{r}_len{L}.npy"));
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return std::tie(a.k, a.r) < std::tie(b.k, b.r); });
  for (std::size_t i = 1; i < entries.size(); ++i)
    if (entries[i].k == entries[i - 1].k && entries[i].r == entries[i - 1].r)
      throw InputError(entries[i].path, "",
                       fmt::format("sample {} repeat {} appears twice (also {})", entries[i].k, entries[i].r,
                                   entries[i - 1].path));

  std::vector<std::string> prompts;
  if (!prompts_file.empty()) {
    for (std::string line : read_text_lines(prompts_file)) {
      auto hash = line.rfind('#');
      if (hash != std::string::npos && hash + 1 < line.size() &&
          std::all_of(line.begin() + static_cast<std::ptrdiff_t>(hash) + 1, line.end(),
                      [](char c) { return c >= '0' && c <= '9'; }))
        line.resize(hash);
      prompts.push_back(line);
    }
  }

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
      s.texts = {prompts[static_cast<std::size_t>(e.k)]};
    }
    sequences.push_back(std::move(s));
  }
  return pack_joint_sequences(std::move(sequences), 20.0, folder);
}

}  // namespace unihm::baselines
