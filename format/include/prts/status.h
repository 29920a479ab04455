// Status and Result<T>: the one error type of prtbake. A Status says what failed and where
// (file, line, chunk or byte offset, folded into the message by whoever knows it). Exceptions do
// not cross module boundaries; tools turn a Status into a message and an exit code.
#pragma once

#include <cassert>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

namespace prt {

enum class StatusCode {
  kOk = 0,
  kInvalidInput,  // the user's input is wrong: bad file, bad flag, corrupt data (exit 2)
  kIoError,       // the operating system refused a read or write (exit 2)
  kUnsupported,   // a valid input that uses a feature we do not implement (exit 2)
  kOutOfMemory,   // a limit would be exceeded (exit 2)
  kInternal,      // a bug or an unexpected library failure (exit 1)
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // The exit code a command-line tool should return for this status.
  int exit_code() const {
    if (ok()) return 0;
    return code_ == StatusCode::kInternal ? 1 : 2;
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidInput(std::string message) { return {StatusCode::kInvalidInput, std::move(message)}; }
inline Status IoError(std::string message) { return {StatusCode::kIoError, std::move(message)}; }
inline Status Unsupported(std::string message) { return {StatusCode::kUnsupported, std::move(message)}; }
inline Status Internal(std::string message) { return {StatusCode::kInternal, std::move(message)}; }

// A value or the Status saying why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}                                  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) { assert(!status_.ok()); }  // NOLINT

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  // The value; asking a failed Result for it is a programming error, which ends the process with
  // the status's message (in every build, not only with assertions on).
  T& value() & {
    if (!value_) Unchecked();
    return *value_;
  }
  const T& value() const& {
    if (!value_) Unchecked();
    return *value_;
  }
  T&& value() && {
    if (!value_) Unchecked();
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  [[noreturn, gnu::cold, gnu::noinline]] void Unchecked() const {
    std::fprintf(stderr, "internal error: the value of a failed Result was used: %s\n",
                 status_.message().c_str());
    std::abort();
  }
  Status status_;
  std::optional<T> value_;
};

}  // namespace prt

// Returns early from the enclosing function when `expr` (a Status) is not ok.
#define PRT_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::prt::Status prt_status_ = (expr);        \
    if (!prt_status_.ok()) return prt_status_; \
  } while (0)

#define PRT_CONCAT_INNER(a, b) a##b
#define PRT_CONCAT(a, b) PRT_CONCAT_INNER(a, b)
// `PRT_ASSIGN_OR_RETURN(auto x, f())` binds the value of a Result or returns its Status.
#define PRT_ASSIGN_OR_RETURN(lhs, expr) \
  PRT_ASSIGN_OR_RETURN_IMPL(PRT_CONCAT(prt_result_, __LINE__), lhs, expr)
#define PRT_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()
