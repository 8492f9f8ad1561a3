#pragma once
// A motion set's joint positions: its own float vector, or a read-only view of memory that another
// owner keeps alive (a numpy array handed to `unihm_eval.score`), so a set of hundreds of MB is
// scored without being copied. Reads go to the view; the first write copies it into the buffer's own
// vector (copy on write), so the other owner's memory is never changed.
#include <algorithm>
#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace unihm {

class JointBuffer {
 public:
  JointBuffer() = default;
  JointBuffer(std::vector<float> values) : owned_(std::move(values)) {}  // NOLINT: a vector is a buffer
  JointBuffer& operator=(std::vector<float> values) {
    drop_view();
    owned_ = std::move(values);
    return *this;
  }

  // A view of n floats at `data`; `keep_alive` holds their owner until the last copy of the view goes.
  static JointBuffer borrow(const float* data, std::size_t n, std::shared_ptr<const void> keep_alive) {
    JointBuffer b;
    b.view_ = data;
    b.view_size_ = n;
    b.keep_alive_ = std::move(keep_alive);
    return b;
  }
  bool borrowed() const { return view_ != nullptr; }

  std::size_t size() const { return view_ ? view_size_ : owned_.size(); }
  bool empty() const { return size() == 0; }
  const float* data() const { return view_ ? view_ : owned_.data(); }
  float* data() {
    own();
    return owned_.data();
  }
  const float* begin() const { return data(); }
  const float* end() const { return data() + size(); }
  float* begin() { return data(); }
  float* end() { return data() + size(); }
  const float& operator[](std::size_t i) const { return data()[i]; }
  float& operator[](std::size_t i) { return data()[i]; }

  void assign(std::size_t n, float value) {
    drop_view();
    owned_.assign(n, value);
  }
  template <class It>
  void assign(It first, It last) {
    std::vector<float> values(first, last);  // first..last may point into the view
    drop_view();
    owned_ = std::move(values);
  }
  void resize(std::size_t n) {
    own();
    owned_.resize(n);
  }
  // The values as a vector (moved out when owned, copied from a view).
  std::vector<float> to_vector() && {
    if (view_) return std::vector<float>(view_, view_ + view_size_);
    return std::move(owned_);
  }

  friend bool operator==(const JointBuffer& a, const JointBuffer& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
  }
  friend bool operator!=(const JointBuffer& a, const JointBuffer& b) { return !(a == b); }

 private:
  void own() {
    if (!view_) return;
    owned_.assign(view_, view_ + view_size_);
    drop_view();
  }
  void drop_view() {
    view_ = nullptr;
    view_size_ = 0;
    keep_alive_.reset();
  }

  std::vector<float> owned_;
  const float* view_ = nullptr;
  std::size_t view_size_ = 0;
  std::shared_ptr<const void> keep_alive_;
};

}  // namespace unihm
