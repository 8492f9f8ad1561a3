#pragma once
// The motions `view` and `render` show: items --index of SET, each followed by the same item of
// every --compare set (side by side), with meshes and grids from --objects / --scenes.
#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "reports/motion_view.hpp"

namespace unihm::cli {

struct MotionSelection {
  std::string set;
  std::vector<std::string> compare;
  std::vector<std::int64_t> index;  // empty: the first `default_count`
  std::string objects, scenes;      // "": objects/ and scenes/ beside each set
};

void add_selection_options(CLI::App& cmd, MotionSelection& s);
// InputError naming the file and --index for an item a set does not have.
std::vector<ViewedMotion> selected_motions(const MotionSelection& s, std::int64_t default_count = 4);

}  // namespace unihm::cli
