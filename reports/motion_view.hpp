#pragma once
// Looking at motions: one self-contained HTML page (inline JavaScript, nothing fetched) animating
// stick figures of the joints on a floor grid, several motions side by side with their captions,
// play/pause, a frame slider and a speed choice; an object's mesh posed per frame (world = s R v + t)
// and a scene's occupied voxels when the set names them. `unihm-eval view` and `report --samples`.
#include <cstdint>
#include <string>
#include <vector>

#include "io/motion_set.hpp"

namespace unihm {

struct ViewedMotion {
  std::string label;    // e.g. "gen.npz #3"
  std::string caption;  // "" when the set has none
  double fps = 20.0;
  std::int64_t frames = 0;
  int num_joints = kNumJoints;
  std::vector<float> joints;  // (frames, num_joints, 3), y-up
  // Object (empty when none): rest-frame mesh and per frame 3x3 (s R, row-major) then t.
  std::vector<float> object_vertices;    // (V, 3)
  std::vector<std::int32_t> object_faces;  // (F, 3)
  std::vector<float> object_pose;        // (frames, 12)
  // Scene (empty when none): centres of occupied voxels, subsampled to a few thousand.
  std::vector<float> voxel_centres;  // (M, 3)
  float voxel_size = 0.0f;
};

// Where `view` finds meshes and grids: <objects_dir>/<object_name>.obj|.ply, <scenes_dir>/<scene_name>.npy.
struct ViewAssets {
  std::string objects_dir, scenes_dir;
};

// Motion `i` of `set` over its true length; the object and scene when the set names them and the
// folder has them (a named mesh or grid that is missing is an InputError naming the file).
ViewedMotion viewed_motion(const MotionSet& set, std::int64_t i, const std::string& label, const ViewAssets& assets);

// The whole page.
std::string motion_view_html(const std::vector<ViewedMotion>& motions, const std::string& title);
// The <div> and <script> that animate `motions` inside another page (report --samples); `id` keeps
// several on one page apart.
std::string motion_view_fragment(const std::vector<ViewedMotion>& motions, const std::string& id);

}  // namespace unihm
