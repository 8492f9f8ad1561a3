#include <catch2/catch.hpp>

#include <memory>
#include <utility>
#include <vector>

#include "io/joint_buffer.hpp"

using unihm::JointBuffer;

TEST_CASE("a borrowed joint buffer reads in place and copies on its first write", "[motion_set]") {
  auto owner = std::make_shared<std::vector<float>>(std::vector<float>{1, 2, 3, 4, 5, 6});
  std::weak_ptr<std::vector<float>> alive = owner;
  JointBuffer b = JointBuffer::borrow(owner->data(), owner->size(), owner);
  const float* at = owner->data();
  owner.reset();  // the view keeps it alive
  REQUIRE(!alive.expired());
  const JointBuffer& view = b;
  CHECK(view.borrowed());
  CHECK(view.data() == at);  // no copy
  CHECK(view.size() == 6);
  CHECK(view[4] == 5.0f);

  JointBuffer copy = b;  // copies share the view (read through a const reference: a non-const
  CHECK(std::as_const(copy).data() == at);  // data() is a write access and copies)

  b[0] = 10.0f;  // a write: b gets its own values, the owner's memory is unchanged
  CHECK(!b.borrowed());
  CHECK(b.data() != at);
  CHECK(b[0] == 10.0f);
  CHECK(at[0] == 1.0f);
  CHECK(std::as_const(copy)[1] == 2.0f);
  CHECK(std::as_const(copy).borrowed());
  CHECK(b != copy);
  b[0] = 1.0f;
  CHECK(b == copy);  // equality compares values, wherever they live

  REQUIRE(!alive.expired());  // `copy` still views it
  std::vector<float> out = std::move(copy).to_vector();
  CHECK(out == std::vector<float>{1, 2, 3, 4, 5, 6});
  copy = std::vector<float>{7, 8};  // assigning values drops the view
  CHECK(alive.expired());
  CHECK(copy.size() == 2);

  JointBuffer grow = JointBuffer::borrow(out.data(), out.size(), nullptr);
  grow.resize(8);
  CHECK(grow.size() == 8);
  CHECK(grow[5] == 6.0f);
  CHECK(grow[7] == 0.0f);
  grow.assign(grow.begin() + 1, grow.begin() + 3);  // a range inside its own values
  CHECK(grow == JointBuffer(std::vector<float>{2, 3}));
}
