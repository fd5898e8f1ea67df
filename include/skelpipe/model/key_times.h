// A sampler's key times, shared between the samplers that have the same ones.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <vector>

namespace skelpipe {

// Key times in seconds, strictly increasing. Samplers commonly have the same times (a clip
// exported at a fixed rate uses one input accessor for all of them: the stress clip's 200 samplers
// share 7,201 times), so the times are held by reference to one array: copying a Sampler, or
// giving many samplers the same times, copies a pointer and not the times (11.5 MB of the stress
// clip, and as much fresh memory to fault in). Reading is as from a const std::vector<double>.
// Every change (assignment from a vector, set, push_back, pop_back, resize) is made to times of this
// object's own, copied first when they are shared (copy on write), so a sampler never sees another's
// change. Like a vector, a KeyTimes is changed from one thread at a time; copies that share an array
// may be read from many threads, but not changed from several at once (the sharing count that
// decides whether to copy first is not a synchronisation).
class KeyTimes {
 public:
  using value_type = double;
  using const_iterator = const double*;
  using iterator = const_iterator;  // reading only: see edit()

  KeyTimes() = default;
  KeyTimes(const KeyTimes&) = default;
  KeyTimes& operator=(const KeyTimes&) = default;
  KeyTimes(KeyTimes&& other) noexcept { *this = std::move(other); }
  KeyTimes& operator=(KeyTimes&& other) noexcept {
    times_ = std::move(other.times_);
    refresh_view();
    other.refresh_view();
    return *this;
  }
  KeyTimes(std::vector<double> times) { assign(std::move(times)); }  // NOLINT: a vector is times
  KeyTimes(std::initializer_list<double> times) : KeyTimes(std::vector<double>(times)) {}
  KeyTimes& operator=(std::vector<double> times) {
    assign(std::move(times));
    return *this;
  }
  KeyTimes& operator=(std::initializer_list<double> times) {
    return *this = std::vector<double>(times);
  }

  const std::vector<double>& vector() const { return times_ ? *times_ : no_times(); }
  operator const std::vector<double>&() const { return vector(); }  // NOLINT: reads as a vector
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const double* data() const { return data_; }
  const double* begin() const { return data_; }
  const double* end() const { return data_ + size_; }
  double operator[](std::size_t i) const { return data_[i]; }
  double front() const { return data_[0]; }
  double back() const { return data_[size_ - 1]; }
  // True when both hold the very same array (equal without comparing a value).
  bool shares_with(const KeyTimes& other) const { return times_ && times_ == other.times_; }

  // Changes; the times are this object's own afterwards.
  void set(std::size_t i, double t) {
    own()[i] = t;
    refresh_view();
  }
  void push_back(double t) {
    own().push_back(t);
    refresh_view();
  }
  void pop_back() {
    own().pop_back();
    refresh_view();
  }
  void resize(std::size_t n) {
    own().resize(n);
    refresh_view();
  }
  void clear() { assign({}); }

  friend bool operator==(const KeyTimes& a, const KeyTimes& b) {
    return a.shares_with(b) || a.vector() == b.vector();
  }

 private:
  void assign(std::vector<double> times);
  std::vector<double>& own();  // the times, copied first if another object shares them
  void refresh_view() {
    data_ = times_ ? times_->data() : nullptr;
    size_ = times_ ? times_->size() : 0;
  }
  static const std::vector<double>& no_times();

  std::shared_ptr<std::vector<double>> times_;  // never changed while another object shares it
  const double* data_ = nullptr;                 // times_->data(), kept for one-load reads
  std::size_t size_ = 0;
};

}  // namespace skelpipe
