// Writing and reading a component's SavedState (the state handed over at a runtime swap):
// a tag and a version first, then values in order. A reader that meets another tag or
// version says "not mine" (the component starts fresh); one that runs out of bytes or meets
// a size it does not expect throws, naming the component's tag.
//
// Writer and reader have the same three calls (value, matrix, vector), so that a class can
// list its state once, in a template that either visits:
//   template <class Self, class Archive> static void state_fields(Self& self, Archive& a) {
//     a.value(self.mode_); a.matrix(self.x_); a.vector(self.flags_); }
// and call it with a StateWriter from save (Self const) and a StateReader from restore.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "foothold/component.hpp"   // SavedState


namespace foothold {


/// Values copied as bytes: trivially copyable types, and structs of values such as Eigen's
/// fixed-size matrices (standard layout, nothing to free: no pointer to heap memory).
template <class T>
constexpr bool kCopiedAsBytes = std::is_trivially_copyable_v<T> ||
                                (std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>);

class StateWriter {
 public:
  StateWriter(SavedState& out, const char* tag, std::uint32_t version) : out_(out) {
    out_.clear();
    string(tag);
    value(version);
  }
  template <class T>
  void value(const T& value) {
    static_assert(kCopiedAsBytes<T>, "value() copies bytes");
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(&value);
    out_.insert(out_.end(), bytes, bytes + sizeof value);
  }
  template <class Derived>
  void matrix(const Eigen::PlainObjectBase<Derived>& m, bool /*any_size: the reader's*/ = false) {
    value(static_cast<std::int64_t>(m.rows()));
    value(static_cast<std::int64_t>(m.cols()));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(m.data());
    out_.insert(out_.end(), bytes, bytes + sizeof(typename Derived::Scalar) * m.size());
  }
  template <class T>
  void vector(const std::vector<T>& v, bool /*any_size: the reader's*/ = false) {
    static_assert(kCopiedAsBytes<T>, "vector() copies bytes");
    value(static_cast<std::uint64_t>(v.size()));
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(v.data());
    out_.insert(out_.end(), bytes, bytes + sizeof(T) * v.size());
  }
  void string(const std::string& s) {
    value(static_cast<std::uint64_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
  }

 private:
  SavedState& out_;
};

class StateReader {
 public:
  /// valid() is false when `state` was written under another tag or version.
  StateReader(const SavedState& state, const char* tag, std::uint32_t version)
      : state_(state), tag_(tag) {
    std::uint64_t length = 0;
    if (!peek(length) || length != tag_.size() || state_.size() < 8 + length + 4) return;
    if (std::memcmp(state_.data() + 8, tag_.data(), length) != 0) return;
    at_ = 8 + length;
    std::uint32_t stored = 0;
    value(stored);
    valid_ = stored == version;
  }
  bool valid() const { return valid_; }
  bool at_end() const { return at_ == state_.size(); }

  template <class T>
  void value(T& into) {
    static_assert(kCopiedAsBytes<T>, "value() copies bytes");
    take(&into, sizeof into);
  }
  /// Into a matrix of the size it has (preallocated: a stored size that differs throws), or
  /// of any size when `any_size` (it may then allocate).
  template <class Derived>
  void matrix(Eigen::PlainObjectBase<Derived>& m, bool any_size = false) {
    std::int64_t rows = 0, cols = 0;
    value(rows);
    value(cols);
    if (rows < 0 || cols < 0 ||
        (rows && static_cast<std::uint64_t>(cols) > (state_.size() - at_) / 8 / static_cast<std::uint64_t>(rows)))
      fail("a matrix larger than the state");
    if (rows != m.rows() || cols != m.cols()) {
      if (!any_size)
        fail("a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix where " +
             std::to_string(m.rows()) + "x" + std::to_string(m.cols()) + " is configured");
      m.resize(rows, cols);
    }
    take(m.data(), sizeof(typename Derived::Scalar) * m.size());
  }
  /// Into a vector of the size it has, or of any size when `any_size` (it may then allocate).
  template <class T>
  void vector(std::vector<T>& v, bool any_size = false) {
    static_assert(kCopiedAsBytes<T>, "vector() copies bytes");
    std::uint64_t size = 0;
    value(size);
    if (size > (state_.size() - at_) / (sizeof(T) ? sizeof(T) : 1)) fail("a vector longer than the state");
    if (size != v.size()) {
      if (!any_size)
        fail("a vector of " + std::to_string(size) + " where " + std::to_string(v.size()) +
             " is configured");
      v.resize(size);
    }
    take(v.data(), sizeof(T) * size);
  }

 private:
  bool peek(std::uint64_t& value) const {
    if (state_.size() < sizeof value) return false;
    std::memcpy(&value, state_.data(), sizeof value);
    return true;
  }
  void take(void* into, std::size_t size) {
    if (size > state_.size() - at_) fail("fewer bytes than expected");
    if (size) std::memcpy(into, state_.data() + at_, size);
    at_ += size;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("saved state '" + tag_ + "': " + what);
  }

  const SavedState& state_;
  std::string tag_;
  std::size_t at_ = 0;
  bool valid_ = false;
};

}  // namespace foothold
