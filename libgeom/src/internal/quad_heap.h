// A 4-ary min-heap: half the depth of a binary heap, and the four children of a node are
// contiguous, so a pop touches about half as many cache lines (the collapse queues hold
// millions of entries).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace geom::detail {

// T needs operator<. Ties leave the order to the sequence of operations, which is deterministic.
template <class T>
class QuadHeap {
 public:
  bool empty() const { return v_.empty(); }
  size_t size() const { return v_.size(); }
  const T& top() const { return v_.front(); }
  void clear() { v_.clear(); }

  // Replaces the contents by items, heapified in linear time.
  void assign(std::vector<T> items) {
    v_ = std::move(items);
    if (v_.size() < 2) return;
    for (size_t i = (v_.size() - 2) / 4 + 1; i-- > 0;) sift_down(i);
  }
  void push(const T& x) {
    size_t i = v_.size();
    v_.push_back(x);
    while (i > 0) {
      const size_t p = (i - 1) / 4;
      if (!(v_[i] < v_[p])) break;
      std::swap(v_[i], v_[p]);
      i = p;
    }
  }
  void pop() {
    v_.front() = v_.back();
    v_.pop_back();
    if (!v_.empty()) sift_down(0);
  }

 private:
  void sift_down(size_t i) {
    const size_t n = v_.size();
    const T x = v_[i];
    for (;;) {
      const size_t first = 4 * i + 1;
      if (first >= n) break;
      size_t best = first;
      const size_t last = first + 4 < n ? first + 4 : n;
      for (size_t c = first + 1; c < last; ++c)
        if (v_[c] < v_[best]) best = c;
      if (!(v_[best] < x)) break;
      v_[i] = v_[best];
      i = best;
    }
    v_[i] = x;
  }

  std::vector<T> v_;
};

}  // namespace geom::detail
