// A fixed-capacity FIFO: storage allocated once, pushing onto a full buffer drops the oldest.
#pragma once

#include <cstddef>
#include <vector>

namespace roadprofile {

template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(size_t capacity) : data_(capacity > 0 ? capacity : 1) {}
  size_t size() const { return size_; }
  size_t capacity() const { return data_.size(); }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == data_.size(); }
  void clear() { head_ = size_ = 0; }
  // i = 0 is the oldest element.
  T& operator[](size_t i) { return data_[(head_ + i) % data_.size()]; }
  const T& operator[](size_t i) const { return data_[(head_ + i) % data_.size()]; }
  T& front() { return (*this)[0]; }
  const T& front() const { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }
  // The slot for a new newest element (the oldest is dropped when full); fill it in place.
  T& push_back() {
    if (full()) pop_front();
    ++size_;
    return back();
  }
  void push_back(const T& v) { push_back() = v; }
  void pop_front() {
    head_ = (head_ + 1) % data_.size();
    --size_;
  }
  void pop_back() { --size_; }

 private:
  std::vector<T> data_;
  size_t head_ = 0, size_ = 0;
};

}  // namespace roadprofile
