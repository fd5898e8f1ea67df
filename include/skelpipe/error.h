// Error values for module boundaries (io, stages, pipeline, CLI). Bad input files are expected, so
// they travel as values, not exceptions. Result<T> mirrors std::expected's member names so it can
// be replaced by it once the toolchain has C++23.
#pragma once

#include <cassert>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <variant>

namespace skelpipe {

// One error: a message that reads from the outside in ("FILE: animations[0]: sampler 3: ...").
// Each layer prepends its context with at() as the error passes up.
// An error may carry the code of the check it amounts to (model/finding.h), so that `validate`
// can report a file the reader refuses under a stable code; most errors have none.
class Error {
 public:
  explicit Error(std::string message) : message_(std::move(message)) {}
  const std::string& message() const { return message_; }
  const std::string& code() const { return code_; }
  // Returns a copy with `context` in front: `context: message`.
  Error at(std::string_view context) const {
    Error e(std::string(context) + ": " + message_);
    e.code_ = code_;
    return e;
  }
  // Returns a copy that carries `code`.
  Error with_code(std::string_view code) const {
    Error e(*this);
    e.code_ = code;
    return e;
  }

 private:
  std::string message_;
  std::string code_;
};

// Builds an Error from streamable parts: fail("key ", k, " time ", t, " <= ", prev).
template <typename... Parts>
Error fail(const Parts&... parts) {
  std::ostringstream out;
  out.precision(9);
  (out << ... << parts);
  return Error(out.str());
}

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}           // NOLINT: implicit like std::expected
  Result(Error error) : state_(std::move(error)) {}       // NOLINT
  bool has_value() const { return state_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  T& value() & { assert(has_value()); return std::get<0>(state_); }
  const T& value() const& { assert(has_value()); return std::get<0>(state_); }
  T&& value() && { assert(has_value()); return std::get<0>(std::move(state_)); }
  const Error& error() const { assert(!has_value()); return std::get<1>(state_); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Error> state_;
};

// Success or an Error; converts to true on success, like Result:
//   if (Status s = f(); !s) return s.error();
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)) {}       // NOLINT
  static Status ok() { return {}; }
  bool has_value() const { return !error_; }
  explicit operator bool() const { return !error_; }
  const Error& error() const { assert(error_); return *error_; }

 private:
  std::optional<Error> error_;
};

}  // namespace skelpipe

// Broken internal invariants are bugs, not bad input: checked in debug and test builds.
#ifndef NDEBUG
#define SKELPIPE_ASSERT(cond, message) assert((cond) && (message))
#else
#define SKELPIPE_ASSERT(cond, message) ((void)0)
#endif
