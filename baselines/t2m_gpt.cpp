// T2M-GPT `<name>_pred.npy` folder -> motion set (layout in t2m_gpt.hpp).
#include "baselines/t2m_gpt.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "baselines/joint_sequences.hpp"

namespace unihm::baselines {

MotionSet convert_t2m_gpt(const std::string& folder, const std::string& captions_file, std::string* note) {
  const std::string suffix = "_pred.npy";
  std::vector<JointSequence> sequences;
  std::vector<std::string> names;
  for (const auto& path : list_files(folder, suffix)) {
    JointSequence s;
    s.file = path;
    s.joints = load_joint_npy(path, /*leading_one=*/true, s.frames);
    const std::string file = std::filesystem::path(path).filename().string();
    names.push_back(file.substr(0, file.size() - suffix.size()));
    sequences.push_back(std::move(s));
  }
  const std::int64_t skipped = attach_captions(sequences, names, folder, captions_file);
  if (note)
    *note = skipped == 0 ? "" : fmt::format("{} caption lines of {} name no motion of the folder (skipped)", skipped,
                                            captions_file);
  return pack_joint_sequences(std::move(sequences), 20.0, folder);
}

}  // namespace unihm::baselines
