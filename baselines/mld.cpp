// MLD `<name>.npy` folder -> motion set (layout in mld.hpp).
#include "baselines/mld.hpp"

#include <filesystem>

#include "baselines/joint_sequences.hpp"

namespace unihm::baselines {

MotionSet convert_mld(const std::string& folder, const std::string& captions_file) {
  std::vector<JointSequence> sequences;
  std::vector<std::string> names;
  for (const auto& path : list_files(folder, ".npy")) {
    JointSequence s;
    s.file = path;
    s.joints = load_joint_npy(path, /*leading_one=*/false, s.frames);
    names.push_back(std::filesystem::path(path).stem().string());
    sequences.push_back(std::move(s));
  }
  attach_captions(sequences, names, folder, captions_file);
  return pack_joint_sequences(std::move(sequences), 20.0, folder);
}

}  // namespace unihm::baselines
