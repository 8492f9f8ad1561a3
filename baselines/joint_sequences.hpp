#pragma once
// What the joint-file adapters (T2M-GPT, MoMask, MLD, HumanML3D) share: reading one (T, 22, 3) xyz
// sequence from a .npy with errors that name the file, caption side files, and packing sequences of
// different lengths into one MotionSet (joints zero-padded to the longest, lengths = frames).
#include <cstdint>
#include <string>
#include <vector>

#include "io/motion_set.hpp"

namespace unihm::baselines {

struct JointSequence {
  std::string file;                    // where it came from (errors, documentation)
  std::int64_t frames = 0;             // T
  std::vector<float> joints;           // (T, 22, 3)
  std::vector<std::string> texts;      // captions of this motion (any number, may be empty)
  std::int64_t group = -1;             // prompt index (MoMask), -1 when none
};

// Reads `path` as float (T, 22, 3); with `leading_one`, the shape must be (1, T, 22, 3) (T2M-GPT).
// T >= 1, every value finite. Errors are InputError(path, "<npy>", ...) stating the expected shape.
// `joints`: the joints per frame expected (22; KIT-ML's folders 21).
std::vector<float> load_joint_npy(const std::string& path, bool leading_one, std::int64_t& frames,
                                  int joints = kNumJoints);

// The non-blank lines of a UTF-8 text file, surrounding whitespace stripped (a missing or unreadable
// file is an InputError naming it).
std::vector<std::string> read_text_lines(const std::string& path);
// Every line (as Python's readlines sees them), surrounding whitespace stripped, blank ones kept.
std::vector<std::string> read_all_lines(const std::string& path);

// The regular files of `folder` whose name ends with `suffix`, sorted by name. A missing folder, or
// one without any such file, is an InputError naming the folder.
std::vector<std::string> list_files(const std::string& folder, const std::string& suffix);

// Captions "name<TAB>caption" per line (a name may repeat: more captions for that motion). Lines
// without a tab are an InputError naming the file and line.
struct NamedCaptions {
  std::vector<std::string> names;
  std::vector<std::string> captions;
};
NamedCaptions read_named_captions(const std::string& path);

// Captions of named motions (T2M-GPT, MLD): with `captions_file` ("" for none), the file's
// "name<TAB>caption" lines (every motion needs at least one; lines naming no motion, e.g. the rest of
// a test split whose motions were not generated, are skipped and counted); otherwise
// `<folder>/<name>.txt` beside each motion (every non-blank line one caption, HumanML3D
// `caption#tokens#from#to` lines kept whole) when any such file exists, and then every motion needs
// one; otherwise no texts. Returns the number of caption lines skipped.
std::int64_t attach_captions(std::vector<JointSequence>& sequences, const std::vector<std::string>& names,
                             const std::string& folder, const std::string& captions_file);

// N = sequences.size(), T = the longest; joints past a motion's frames are 0; texts (N, K) padded
// with "" to the largest K (no texts key when no sequence has one); group set when every sequence
// has one (all >= 0). `label` names errors (e.g. the input folder).
// `joints` per frame: 22, or 21 for a KIT-ML set (skeleton 'kit').
MotionSet pack_joint_sequences(std::vector<JointSequence>&& sequences, double fps, const std::string& label,
                               int joints = kNumJoints);

}  // namespace unihm::baselines
