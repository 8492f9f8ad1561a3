// The adapters (baselines/): unihm_eval.convert_mdm, convert_t2m_gpt, convert_momask, convert_humanml3d,
// convert_mld, convert_omomo_chois. Each returns the motion-set dict load_motion_set returns, so
// unihm_eval.save_motion_set(path, **d) writes it. Pickled inputs (MDM's results.npy, np.save'd dict
// .npy sequences) are read here with numpy.load(allow_pickle=True): only load files you trust.
#include <fmt/format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "baselines/humanml3d_folder.hpp"
#include "baselines/mdm.hpp"
#include "baselines/mld.hpp"
#include "baselines/momask.hpp"
#include "baselines/omomo_chois.hpp"
#include "baselines/t2m_gpt.hpp"
#include "bindings/bindings.hpp"
#include "bindings/motion_set_convert.hpp"
#include "io/input_error.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace unihm::bindings {
namespace {

// numpy.load(path, allow_pickle=True) of an np.save'd dict -> the dict; errors name the file.
py::dict load_pickled_dict(const std::string& path, const char* what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, "", "no such file");
  py::module_ np = py::module_::import("numpy");
  py::object loaded;
  try {
    loaded = np.attr("load")(path, py::arg("allow_pickle") = true);
  } catch (py::error_already_set& e) {
    throw InputError(path, "", fmt::format("numpy.load failed: {}", e.what()));
  }
  if (py::isinstance<py::array>(loaded)) {
    py::array a = loaded.cast<py::array>();
    if (a.ndim() == 0 && a.dtype().kind() == 'O') {
      py::object item = loaded.attr("item")();
      if (py::isinstance<py::dict>(item)) return item.cast<py::dict>();
    }
    throw InputError(path, "",
                     fmt::format("expected {} (np.save of a dict), got an array of dtype {} and shape {}", what,
                                 py::str(a.dtype()).cast<std::string>(),
                                 py::str(loaded.attr("shape")).cast<std::string>()));
  }
  throw InputError(path, "", fmt::format("expected {} (np.save of a dict), got {}", what,
                                         py::str(py::type::of(loaded)).cast<std::string>()));
}

std::string keys_of(const py::dict& d) {
  std::vector<std::string> keys;
  for (auto item : d) keys.push_back(py::str(item.first).cast<std::string>());
  return keys.empty() ? "none" : fmt::format("{}", fmt::join(keys, ", "));
}

std::int64_t dict_int(const py::dict& d, const char* key, const std::string& label) {
  try {
    py::object v = d[key];
    py::module_ np = py::module_::import("numpy");
    py::array a = np.attr("asarray")(v);
    if (a.size() != 1 || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
      throw InputError(label, key, fmt::format("expected one integer, got {}", py::repr(v).cast<std::string>()));
    return a.attr("item")().cast<std::int64_t>();
  } catch (py::error_already_set& e) {
    throw InputError(label, key, fmt::format("expected one integer: {}", e.what()));
  }
}

py::dict convert_mdm(const fs::path& path_in) {
  const std::string path = path_in.string();
  py::dict d = load_pickled_dict(path, "MDM's results dict");
  for (const char* key : {"motion", "lengths", "num_samples", "num_repetitions"})
    if (!d.contains(key)) throw InputError(path, key, fmt::format("missing key (found keys: {})", keys_of(d)));
  baselines::MdmResults r;
  r.motion = numpy_to_npy(d["motion"], path, "motion");
  r.lengths = numpy_to_npy(d["lengths"], path, "lengths");
  r.num_samples = dict_int(d, "num_samples", path);
  r.num_repetitions = dict_int(d, "num_repetitions", path);
  if (d.contains("text")) {
    py::object text = d["text"];
    if (py::isinstance<py::str>(text) || !py::hasattr(text, "__iter__"))
      throw InputError(path, "text", "expected a list of captions");
    std::int64_t i = 0;
    for (auto item : text) {
      if (!py::isinstance<py::str>(item))
        throw InputError(path, "text", fmt::format("not a string: {}", py::repr(item).cast<std::string>()), i);
      r.text.push_back(item.cast<std::string>());
      ++i;
    }
  }
  MotionSet set;
  {
    py::gil_scoped_release release;
    set = baselines::motion_set_from_mdm(r, path);
  }
  return motion_set_to_dict(std::move(set));
}

// str / PathLike or a list of them; folders expand to their .npz/.npy files, sorted.
std::vector<std::string> expand_paths(const py::object& paths) {
  std::vector<py::object> items;
  if (py::isinstance<py::str>(paths) || py::hasattr(paths, "__fspath__")) {
    items.push_back(paths);
  } else {
    for (auto item : paths) items.push_back(py::reinterpret_borrow<py::object>(item));
  }
  py::module_ os = py::module_::import("os");
  std::vector<std::string> out;
  for (const auto& item : items) {
    const std::string p = os.attr("fspath")(item).cast<std::string>();
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> files;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.path().extension() == ".npz" || e.path().extension() == ".npy") files.push_back(e.path().string());
      std::sort(files.begin(), files.end());
      if (files.empty()) throw InputError(p, "", "no .npz or .npy sequence files in the folder");
      out.insert(out.end(), files.begin(), files.end());
    } else {
      out.push_back(p);
    }
  }
  if (out.empty()) throw InputError("", "paths", "no OMOMO/CHOIS sequence given");
  return out;
}

py::dict convert_omomo_chois(const py::object& paths, bool fold_scale) {
  static const char* keys[] = {"trans", "root_orient", "pose_body", "obj_name", "obj_rot", "obj_trans", "obj_scale"};
  std::vector<baselines::HoiSequence> seqs;
  py::module_ np = py::module_::import("numpy");
  for (const auto& path : expand_paths(paths)) {
    baselines::HoiSequence s;
    s.label = path;
    if (fs::path(path).extension() == ".npy") {
      py::dict d = load_pickled_dict(path, "an OMOMO/CHOIS sequence dict");
      for (const char* key : keys)
        if (d.contains(key) && !d[key].is_none()) s.arrays.emplace(key, numpy_to_npy(d[key], path, key));
    } else {
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) throw InputError(path, "", "no such file");
      py::object z;
      try {
        z = np.attr("load")(path, py::arg("allow_pickle") = false);
      } catch (py::error_already_set& e) {
        throw InputError(path, "", fmt::format("numpy.load failed: {}", e.what()));
      }
      if (!py::hasattr(z, "files")) throw InputError(path, "", "not an .npz archive");
      py::list files = z.attr("files");
      for (const char* key : keys)
        if (files.contains(py::str(key))) {
          py::object v;
          try {
            v = z.attr("__getitem__")(key);
          } catch (py::error_already_set& e) {
            throw InputError(path, key, fmt::format("cannot read: {}", e.what()));
          }
          s.arrays.emplace(key, numpy_to_npy(v, path, key));
        }
    }
    seqs.push_back(std::move(s));
  }
  baselines::HoiOptions o;
  o.fold_scale = fold_scale;
  MotionSet set;
  {
    py::gil_scoped_release release;
    set = baselines::convert_omomo_chois(seqs, o);
  }
  return motion_set_to_dict(std::move(set));
}

std::string opt(const std::optional<fs::path>& p) { return p ? p->string() : std::string(); }

}  // namespace

void bind_baselines(py::module_& m) {
  m.def("convert_mdm", &convert_mdm, py::arg("path"),
        "MDM's results.npy (np.save of a dict: motion (N, 22, 3, T) xyz, text, lengths, num_samples, "
        "num_repetitions; item = rep * num_samples + sample) -> motion-set dict: joints (N, T, 22, 3), "
        "lengths, texts (N,), fps 20, group = sample index when num_repetitions > 1. Unpickles the file "
        "(numpy.load(allow_pickle=True)): only convert files you trust. Raises InputError naming the file "
        "and key. Save with save_motion_set(out, **d).");
  m.def(
      "convert_t2m_gpt",
      [](const fs::path& folder, const std::optional<fs::path>& captions) {
        MotionSet set;
        {
          py::gil_scoped_release release;
          set = baselines::convert_t2m_gpt(folder.string(), opt(captions));
        }
        return motion_set_to_dict(std::move(set));
      },
      py::arg("folder"), py::arg("captions") = py::none(),
      "Folder of T2M-GPT <name>_pred.npy (1, T, 22, 3) -> motion-set dict (ordered by name, padded to the "
      "longest, fps 20). Captions from `captions` ('name<TAB>caption' lines) or <name>.txt beside each file.");
  m.def(
      "convert_momask",
      [](const fs::path& folder, const std::optional<fs::path>& prompts, bool ik) {
        MotionSet set;
        {
          py::gil_scoped_release release;
          set = baselines::convert_momask(folder.string(), opt(prompts), ik);
        }
        return motion_set_to_dict(std::move(set));
      },
      py::arg("folder"), py::arg("prompts") = py::none(), py::arg("ik") = false,
      "MoMask's joints folder of sample{k}_repeat{r}_len{L}.npy (L, 22, 3) -> motion-set dict ordered by "
      "(k, r), group = k, fps 20 (ik=True: the _ik files). `prompts`: the --text_path file, line k = sample "
      "k (a trailing '#<length>' is removed). The array's frames must equal L of the name.");
  m.def(
      "convert_humanml3d",
      [](const fs::path& root, const std::string& split, std::optional<std::int64_t> min_frames,
         std::int64_t max_frames, bool segments, const std::string& dataset) {
        baselines::HumanML3DOptions o;
        o.split = split;
        o.dataset = dataset;
        o.min_frames = min_frames.value_or(-1);
        o.max_frames = max_frames;
        o.segments = segments;
        baselines::HumanML3DConversion c;
        {
          py::gil_scoped_release release;
          c = baselines::convert_humanml3d(root.string(), o);
        }
        if (c.dropped_length + c.dropped_no_caption + c.dropped_segments > 0)
          PyErr_WarnEx(PyExc_UserWarning, c.summary().c_str(), 1);
        return motion_set_to_dict(std::move(c.set));
      },
      py::arg("root"), py::arg("split") = "test", py::arg("min_frames") = py::none(), py::arg("max_frames") = 200,
      py::arg("segments") = true, py::arg("dataset") = "auto",
      "HumanML3D root (new_joints/, new_joint_vecs/, texts/, <split>.txt) -> ground-truth motion-set dict: "
      "motions with min_frames <= T < max_frames, from/to caption segments as their own items (segments), "
      "caption lines kept whole as texts (N, K), features (N, T, 263). Warns with the counts dropped. "
      "KIT-ML roots (new_joints (T, 21, 3), new_joint_vecs (T, 251)) too: dataset 'auto' reads which from the "
      "joints ('humanml3d' / 'kit' insist); KIT-ML sets get skeleton 'kit', fps 12.5, features (N, T, 251), "
      "min_frames default 24 (HumanML3D 40).");
  m.def(
      "convert_mld",
      [](const fs::path& folder, const std::optional<fs::path>& captions) {
        MotionSet set;
        {
          py::gil_scoped_release release;
          set = baselines::convert_mld(folder.string(), opt(captions));
        }
        return motion_set_to_dict(std::move(set));
      },
      py::arg("folder"), py::arg("captions") = py::none(),
      "Folder of MLD <name>.npy (T, 22, 3) -> motion-set dict (ordered by name, fps 20). Captions from "
      "`captions` ('name<TAB>caption' lines) or <name>.txt beside each file.");
  m.def("convert_omomo_chois", &convert_omomo_chois, py::arg("paths"), py::arg("fold_scale") = false,
        "OMOMO/CHOIS sequences (a path, a folder or a list; .npz, or np.save'd dict .npy which is "
        "unpickled) with trans (T,3), root_orient (T,3), pose_body (T,63), optional obj_name, obj_rot "
        "(T,3,3), obj_trans (T,3), obj_scale -> motion-set dict at 30 fps converted z-up -> y-up "
        "((x,y,z) -> (x,z,-y)), joints by SMPL forward kinematics; baselines/omomo_chois.hpp documents "
        "every convention. obj_scale must be 1 unless fold_scale (object_rot = s R).");
}

}  // namespace unihm::bindings
