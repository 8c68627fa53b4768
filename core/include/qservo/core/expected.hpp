#pragma once
// Expected<T>: the result of an operation that can fail on bad input.
//
// Core validates at its boundary and reports *what* was wrong as text meant for a person
// ("quaternion has zero norm"); the caller adds *where* (file, line, column, field), because
// only the caller knows it. There are no exceptions in core's hot paths; building functions
// return Expected, sampling functions are total.
#include <string>
#include <utility>
#include <variant>

namespace qservo {

/// Why a value could not be built from its input.
struct Error {
  std::string message;  ///< human-readable, lower case, no trailing period
};

template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : storage_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Expected(Error error) : storage_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  [[nodiscard]] bool has_value() const noexcept { return storage_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }

  /// Precondition: has_value().
  [[nodiscard]] const T& value() const& { return std::get<0>(storage_); }
  [[nodiscard]] T& value() & { return std::get<0>(storage_); }
  [[nodiscard]] T&& value() && { return std::get<0>(std::move(storage_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// Precondition: !has_value().
  [[nodiscard]] const Error& error() const { return std::get<1>(storage_); }

 private:
  std::variant<T, Error> storage_;
};

/// Shorthand for building a failure: `return fail("axis has zero length");`
inline Error fail(std::string message) { return Error{std::move(message)}; }

}  // namespace qservo
