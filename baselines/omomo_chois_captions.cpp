// OMOMO / CHOIS caption json files -> HoiSequence texts (layouts in omomo_chois.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "baselines/omomo_chois.hpp"
#include "io/input_error.hpp"

namespace fs = std::filesystem;

namespace unihm::baselines {
namespace {

// {seq_name: text} (OMOMO's annotations) or {"text": text} (CHOIS's text_json_files).
std::string caption_of(const std::string& path, const std::string& seq_name) {
  std::ifstream in(path, std::ios::binary);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "", fmt::format("not valid json: {}", e.what()));
  }
  for (const std::string& key : {seq_name, std::string("text")})
    if (j.is_object() && j.contains(key)) {
      if (!j[key].is_string()) throw InputError(path, key, "expected a caption string");
      return j[key].get<std::string>();
    }
  throw InputError(path, "", fmt::format("expected {{\"text\": ...}} or {{\"{}\": ...}}", seq_name));
}

std::string object_of(const std::string& seq_name) {
  const auto a = seq_name.find('_');
  if (a == std::string::npos) return "";
  const auto b = seq_name.find('_', a + 1);
  return seq_name.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
}

}  // namespace

void attach_hoi_captions(std::vector<HoiSequence>& sequences, const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder, "", "not a folder of caption .json files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().extension() == ".json") files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(folder, "", "no .json caption files in the folder");
  for (auto& s : sequences) {
    const std::string seq = hoi_sequence_name(s);
    // CHOIS: <seq_name>_<object>_sidx_<s>_eidx_<e>_sample_cnt_<k>.json
    const std::string chois_prefix = seq + "_" + object_of(seq) + "_sidx_";
    s.texts.clear();
    for (const auto& f : files)
      if (f == seq + ".json" || f.rfind(chois_prefix, 0) == 0) {
        std::string text = caption_of((fs::path(folder) / f).string(), seq);
        if (std::find(s.texts.begin(), s.texts.end(), text) == s.texts.end()) s.texts.push_back(std::move(text));
      }
    if (s.texts.empty())
      throw InputError(folder, seq,
                       fmt::format("no caption file for sequence {} ({}.json or {}*.json)", s.label, seq, chois_prefix));
  }
}

}  // namespace unihm::baselines
