// Status and StatusOr<T>: the error currency of engine, hw and store. No exception crosses a
// module boundary; a failing call says what failed (code), why (message) and, for bad input,
// which field (field). Thread-safe as values.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace engine {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // bad input; field() names it
  kNotFound,            // a file, run or key that does not exist
  kCorrupt,             // a file or blob that fails its checks (magic, checksum, sizes)
  kIoError,             // the operating system refused a read or a write
  kFailedPrecondition,  // valid input at the wrong time (e.g. resume without a checkpoint)
  kCancelled,           // stopped on request
  kInternal,            // a bug or a numerical failure (NaN) we detected
};

const char* StatusCodeName(StatusCode code);

class Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string field, std::string message) {
    return Status(StatusCode::kInvalidArgument, std::move(message), std::move(field));
  }
  static Status NotFound(std::string message) {
    return {StatusCode::kNotFound, std::move(message)};
  }
  static Status Corrupt(std::string message) { return {StatusCode::kCorrupt, std::move(message)}; }
  static Status IoError(std::string message) { return {StatusCode::kIoError, std::move(message)}; }
  static Status FailedPrecondition(std::string message) {
    return {StatusCode::kFailedPrecondition, std::move(message)};
  }
  static Status Cancelled(std::string message) {
    return {StatusCode::kCancelled, std::move(message)};
  }
  static Status Internal(std::string message) {
    return {StatusCode::kInternal, std::move(message)};
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const std::string& field() const { return field_; }
  // "invalid_argument: frames: must be >= 1" (field omitted when empty).
  std::string ToString() const;

 private:
  Status(StatusCode code, std::string message, std::string field = {})
      : code_(code), message_(std::move(message)), field_(std::move(field)) {}
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string field_;
};

// Either a value or a non-ok Status.
template <class T>
class StatusOr {
 public:
  StatusOr(Status status) : data_(std::move(status)) {}  // NOLINT: implicit by design
  StatusOr(T value) : data_(std::move(value)) {}         // NOLINT: implicit by design
  bool ok() const { return std::holds_alternative<T>(data_); }
  const Status& status() const {
    static const Status kOkStatus;
    return ok() ? kOkStatus : std::get<Status>(data_);
  }
  T& value() & { return std::get<T>(data_); }
  const T& value() const& { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<Status, T> data_;
};

}  // namespace engine

#define ENGINE_RETURN_IF_ERROR(expr)               \
  do {                                             \
    ::engine::Status status_macro_ = (expr);       \
    if (!status_macro_.ok()) return status_macro_; \
  } while (0)
