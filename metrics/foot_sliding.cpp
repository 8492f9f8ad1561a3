// CHOIS foot sliding with the floor estimated from static toe heights (1-D DBSCAN, sklearn's labels).
#include "metrics/foot_sliding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace unihm {
namespace {

constexpr int kJoints = 22;
constexpr int kLeftAnkle = 7, kRightAnkle = 8, kLeftToe = 10, kRightToe = 11;
constexpr double kAnkleHeight = 0.08, kToeHeight = 0.04;

void check_joints(const ConstRowsF& joints, const FootSlidingOptions& o) {
  if (joints.cols() != kJoints * 3)
    throw std::invalid_argument("foot_sliding: joints must be (T, 66) = (T, 22, 3), got (T, " +
                                std::to_string(joints.cols()) + ")");
  if (o.up_axis < 0 || o.up_axis > 2) throw std::invalid_argument("foot_sliding: up_axis must be 0, 1 or 2");
  if (!joints.allFinite()) throw std::invalid_argument("foot_sliding: non-finite joint position");
}

Eigen::Vector3d joint(const ConstRowsF& joints, Eigen::Index f, int j) {
  return joints.row(f).segment<3>(3 * j).transpose().cast<double>();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// sklearn DBSCAN labels on 1-D values: cores have >= min_samples values within eps (inclusive, self
// counted); clusters are the eps-chains of cores, numbered in order of their first core's index;
// a border value joins the earliest-numbered cluster that reaches it; the rest is noise (-1).
std::vector<int> dbscan_1d(const std::vector<double>& x, double eps, int min_samples) {
  const std::size_t n = x.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<char> core(n, 0);
  for (std::size_t r = 0, lo = 0, hi = 0; r < n; ++r) {  // sliding window over sorted values
    while (x[order[r]] - x[order[lo]] > eps) ++lo;
    while (hi < n && x[order[hi]] - x[order[r]] <= eps) ++hi;
    core[order[r]] = static_cast<int>(hi - lo) >= min_samples;
  }
  std::vector<int> component(n, -1);  // chains of cores in sorted order
  int components = 0;
  double last_core = 0;
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = order[r];
    if (!core[i]) continue;
    if (components == 0 || x[i] - last_core > eps) ++components;
    component[i] = components - 1;
    last_core = x[i];
  }
  std::vector<std::size_t> first_core(static_cast<std::size_t>(components), n);
  for (std::size_t i = 0; i < n; ++i)
    if (core[i]) first_core[component[i]] = std::min(first_core[component[i]], i);
  std::vector<int> rank(static_cast<std::size_t>(components));  // discovery order of each chain
  std::vector<int> by_first(static_cast<std::size_t>(components));
  std::iota(by_first.begin(), by_first.end(), 0);
  std::sort(by_first.begin(), by_first.end(), [&](int a, int b) { return first_core[a] < first_core[b]; });
  for (int k = 0; k < components; ++k) rank[by_first[k]] = k;
  std::vector<int> labels(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (core[i]) {
      labels[i] = rank[component[i]];
      continue;
    }
    for (std::size_t j = 0; j < n; ++j)  // border: earliest cluster with a core within eps
      if (core[j] && std::abs(x[i] - x[j]) <= eps && (labels[i] < 0 || rank[component[j]] < labels[i]))
        labels[i] = rank[component[j]];
  }
  return labels;
}

// One joint's CHOIS sliding sum: frames f < T-1 below H add |d_f (2 - 2^(h_f / H))|.
double joint_sliding(const ConstRowsF& joints, int j, double floor, double height, int up) {
  const int a = up == 0 ? 1 : 0, b = up == 2 ? 1 : 2;  // the two horizontal axes
  double sum = 0;
  for (Eigen::Index f = 0; f + 1 < joints.rows(); ++f) {
    const Eigen::Vector3d p = joint(joints, f, j), q = joint(joints, f + 1, j);
    const double h = p[up] - floor;
    if (!(h < height)) continue;
    const double disp = std::hypot(q[a] - p[a], q[b] - p[b]);
    sum += std::abs(disp * (2.0 - std::pow(2.0, h / height)));
  }
  return sum;
}

}  // namespace

double floor_height_from_toes(const ConstRowsF& joints, const FootSlidingOptions& options) {
  check_joints(joints, options);
  const Eigen::Index frames = joints.rows();
  std::vector<double> heights;
  for (int toe : {kLeftToe, kRightToe})  // left toes first, then right, as the public code pools them
    for (Eigen::Index f = 0; f < frames; ++f) {
      const Eigen::Index g = f + 1 < frames ? f : f - 1;  // the last frame repeats the last speed
      if (g < 0) continue;
      const double speed = (joint(joints, g + 1, toe) - joint(joints, g, toe)).norm();
      if (speed < options.static_speed) heights.push_back(joint(joints, f, toe)[options.up_axis]);
    }
  if (heights.empty()) return 0.0;
  const std::vector<int> labels = dbscan_1d(heights, options.cluster_eps, options.cluster_min_samples);
  const int groups = *std::max_element(labels.begin(), labels.end()) + 1;
  double floor = std::numeric_limits<double>::infinity();
  for (int g = -1; g < groups; ++g) {  // noise (-1) is a group of its own, as np.unique(labels) has it
    std::vector<double> members;
    for (std::size_t i = 0; i < heights.size(); ++i)
      if (labels[i] == g) members.push_back(heights[i]);
    if (!members.empty()) floor = std::min(floor, median(members));
  }
  return floor;
}

double foot_sliding(const ConstRowsF& joints, const FootSlidingOptions& options) {
  check_joints(joints, options);
  const Eigen::Index frames = joints.rows();
  if (frames < 2) return 0.0;
  const double floor = options.estimate_floor ? floor_height_from_toes(joints, options) : options.floor_height;
  const int up = options.up_axis;
  double total = 0;
  total += joint_sliding(joints, kLeftAnkle, floor, kAnkleHeight, up);
  total += joint_sliding(joints, kLeftToe, floor, kToeHeight, up);
  total += joint_sliding(joints, kRightAnkle, floor, kAnkleHeight, up);
  total += joint_sliding(joints, kRightToe, floor, kToeHeight, up);
  return total / static_cast<double>(frames) * 1000.0 / 4.0;
}

}  // namespace unihm
