// Error values for bad user input (scene files, meshes, poses, flags).
//
// Loaders and builders return Expected<T>: either a value or an Error whose
// message names the file and the problem. Programmer errors are asserts.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace datnav {

struct Error {  // NOLINT(bugprone-exception-escape): std::string's move is noexcept in practice
  std::string message;  // one line: "<file>: <problem>"
};

template <class T>
class [[nodiscard]] Expected {  // NOLINT(bugprone-exception-escape): moves only throw on bad_alloc
 public:
  Expected(T value) : state_(std::move(value)) {}      // NOLINT: implicit by design
  Expected(Error error) : state_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(state_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(state_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(state_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    assert(!ok());
    return std::get<1>(state_);
  }

 private:
  std::variant<T, Error> state_;
};

// Helper: return make_error("file", "problem") -> Error{"file: problem"}.
inline Error make_error(const std::string& where, const std::string& what) {
  return Error{where.empty() ? what : where + ": " + what};
}

}  // namespace datnav
