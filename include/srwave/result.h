// One error vocabulary for the whole library: every fallible call returns Result<T>.
// Decoders and parsers never throw on bad data; they return an Error with a code and a
// one-line message that names the file (when there is one) and the problem.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace srwave {

enum class ErrorCode {
  kIo,               // file cannot be opened, read or written
  kParse,            // malformed text or binary content, truncated file
  kInvalidMesh,      // out-of-range index, NaN coordinate, empty mesh, polygon faces
  kNonManifold,      // edge with more than two faces, bowtie vertex, inconsistent orientation
  kNotSemiRegular,   // mesh has no subdivision connectivity (or fewer levels than asked)
  kUnsupported,      // valid input that srwave does not handle (unknown format, version)
  kCorrupt,          // checksum mismatch, inconsistent sizes in a binary stream
  kLimit,            // declared size above the safety limits
  kInvalidArgument,  // a caller passed an option that makes no sense
  kBudgetTooSmall    // a byte budget below what the output must hold (a file's fixed part)
};

const char* error_code_name(ErrorCode code);

struct Error {
  ErrorCode code;
  std::string message;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : state_(std::move(error)) {}  // NOLINT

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

// Result of a call that returns nothing on success.
struct Ok {};
using Status = Result<Ok>;

inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

}  // namespace srwave

// Propagates an error from an expression returning Result<U> or Status.
#define SRWAVE_TRY(expr)                                             \
  do {                                                               \
    auto&& srwave_try_result_ = (expr);                              \
    if (!srwave_try_result_.ok()) return srwave_try_result_.error(); \
  } while (0)
