// Contact flags per frame: exact "some point within threshold" queries over a uniform grid.
#include "metrics/contact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unihm {
namespace {

void check_frames(std::int64_t rows, std::int64_t points_per_frame, const char* what) {
  if (points_per_frame <= 0 || rows % points_per_frame != 0)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(rows) +
                                " points are not a whole number of frames of " +
                                std::to_string(points_per_frame) + " points");
}

// Targets bucketed into cubic cells of edge `cell`, sorted by cell key: a query visits the 27 cells
// around its own, which hold every target closer than `cell`.
class TargetGrid {
 public:
  TargetGrid(const Eigen::Ref<const Points3f>& targets, float cell) : targets_(targets), cell_(cell) {
    entries_.reserve(static_cast<std::size_t>(targets.rows()));
    for (Eigen::Index i = 0; i < targets.rows(); ++i)
      entries_.push_back({key(cell_of(targets.row(i).transpose())), static_cast<std::int64_t>(i)});
    std::sort(entries_.begin(), entries_.end());
  }

  // Some target strictly closer than `threshold` (<= cell) to p.
  bool any_within(const Eigen::Vector3f& p, float threshold) const {
    const Eigen::Vector3i c = cell_of(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const std::int64_t k = key(c + Eigen::Vector3i(dx, dy, dz));
          auto it = std::lower_bound(entries_.begin(), entries_.end(), Entry{k, -1});
          for (; it != entries_.end() && it->key == k; ++it)
            if ((targets_.row(it->index).transpose() - p).norm() < threshold) return true;
        }
    return false;
  }

 private:
  struct Entry {
    std::int64_t key, index;
    bool operator<(const Entry& o) const { return key < o.key || (key == o.key && index < o.index); }
  };
  Eigen::Vector3i cell_of(const Eigen::Vector3f& p) const {
    // clamped so the int cast is defined; clamped neighbours stay neighbours
    return (p / cell_).array().floor().max(-1.0e9f).min(1.0e9f).cast<int>().matrix();
  }
  // 21 bits per axis: collisions only merge far-apart cells, which the exact test then rejects.
  static std::int64_t key(const Eigen::Vector3i& c) {
    auto b = [](int v) { return static_cast<std::int64_t>(v & 0x1FFFFF); };
    return (b(c.x()) << 42) | (b(c.y()) << 21) | b(c.z());
  }
  Eigen::Ref<const Points3f> targets_;
  float cell_;
  std::vector<Entry> entries_;
};

}  // namespace

FrameFlags contact_frames_points(const Eigen::Ref<const Points3f>& points, std::int64_t points_per_frame,
                                 const Eigen::Ref<const Points3f>& targets, float threshold) {
  check_frames(points.rows(), points_per_frame, "contact_frames_points");
  if (!(threshold > 0) || !std::isfinite(threshold))
    throw std::invalid_argument("contact_frames_points: threshold must be positive and finite");
  const std::int64_t frames = points.rows() / points_per_frame;
  FrameFlags out(static_cast<std::size_t>(frames), 0);
  if (targets.rows() == 0) return out;
  const TargetGrid grid(targets, threshold);
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t f = 0; f < frames; ++f)
    for (std::int64_t k = 0; k < points_per_frame && !out[f]; ++k)
      out[f] = grid.any_within(points.row(f * points_per_frame + k).transpose(), threshold) ? 1 : 0;
  return out;
}

FrameFlags contact_frames_surface(const SignedDistanceField& surface, const Eigen::Ref<const Points3f>& points,
                                  std::int64_t points_per_frame, float threshold) {
  check_frames(points.rows(), points_per_frame, "contact_frames_surface");
  const std::int64_t frames = points.rows() / points_per_frame;
  Eigen::VectorXf d(points.rows());
  // The cap makes far points cheap; points beyond it read as the cap itself, so cap just above the
  // threshold to keep "<= threshold" exact.
  surface.distance(points, d, threshold * (1.0f + 1e-3f) + 1e-7f);
  FrameFlags out(static_cast<std::size_t>(frames), 0);
  for (std::int64_t f = 0; f < frames; ++f)
    out[f] = (d.segment(f * points_per_frame, points_per_frame).array() <= threshold).any() ? 1 : 0;
  return out;
}

double contact_fraction(const FrameFlags& frames) {
  if (frames.empty()) return 0.0;
  std::int64_t n = 0;
  for (auto v : frames) n += v != 0;
  return static_cast<double>(n) / static_cast<double>(frames.size());
}

ContactAgreement contact_agreement(const FrameFlags& predicted, const FrameFlags& truth) {
  if (predicted.size() != truth.size())
    throw std::invalid_argument("contact_agreement: " + std::to_string(predicted.size()) +
                                " predicted frames vs " + std::to_string(truth.size()) + " ground-truth frames");
  std::int64_t tp = 0, fp = 0, fn = 0, tn = 0;
  for (std::size_t f = 0; f < truth.size(); ++f) {
    const bool p = predicted[f] != 0, t = truth[f] != 0;
    tp += p && t;
    fp += p && !t;
    fn += !p && t;
    tn += !p && !t;
  }
  ContactAgreement a;
  if (tp + fp > 0) a.precision = static_cast<double>(tp) / static_cast<double>(tp + fp);
  if (tp + fn > 0) a.recall = static_cast<double>(tp) / static_cast<double>(tp + fn);
  if (a.precision + a.recall > 0) a.f1 = 2 * a.precision * a.recall / (a.precision + a.recall);
  if (!truth.empty()) a.accuracy = static_cast<double>(tp + tn) / static_cast<double>(truth.size());
  return a;
}

}  // namespace unihm
