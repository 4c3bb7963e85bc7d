#pragma once
/// @file
/// The errors the server's domain (server/app) throws. They say what went wrong in the domain's
/// terms and know nothing of HTTP; the API layer maps each kind to a status and an RFC 9457 body in
/// one place (server/api/problems.cpp):
///
///   NotFound    no such resource (a run, a gain set, a model)
///   Busy        the resource is taken by another operation (one identification at a time, a recording)
///   WrongState  the rig or a run is in a state the command is not allowed in (the state is named)
///   FieldError  a request field is malformed (wrong JSON type or shape) or invalid (out of range,
///               inconsistent with another field): carries field, value and reason
///   Rejected    the request as a whole cannot be done (a fit or redesign failed, matrices that do
///               not fit); the message says why
///   Unavailable what the request needs is not running (no rig, shutting down, no model yet)
///   NotTaken    the realtime loop did not take a command in time (a stalled loop thread): nothing
///               was applied; carries the rig state at that moment
///
/// Every message is a full sentence an operator can act on; FieldError's also names the field.

#include <stdexcept>
#include <string>

namespace server::app {

class DomainError : public std::runtime_error {
 public:
  explicit DomainError(const std::string& message, std::string field = {})
      : std::runtime_error(message), field_(std::move(field)) {}
  /// The request field at fault, empty when none is.
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

class NotFound : public DomainError {
 public:
  using DomainError::DomainError;
};

class Busy : public DomainError {
 public:
  using DomainError::DomainError;
};

class WrongState : public DomainError {
 public:
  using DomainError::DomainError;
};

class Rejected : public DomainError {
 public:
  using DomainError::DomainError;
};

class Unavailable : public DomainError {
 public:
  using DomainError::DomainError;
};

class NotTaken : public DomainError {
 public:
  NotTaken(const std::string& message, std::string rig_state) : DomainError(message), rig_state_(std::move(rig_state)) {}
  /// The rig's state when the wait ended ("levitating").
  const std::string& rig_state() const noexcept { return rig_state_; }

 private:
  std::string rig_state_;
};

class FieldError : public DomainError {
 public:
  enum class Kind {
    invalid,    ///< a value of the right type that is out of range or inconsistent
    malformed,  ///< the wrong JSON type or shape (a string for a number, ragged rows)
  };
  /// `value` is the offending value as text ("7000", "'w'"; empty when the value is not worth
  /// echoing, such as a whole matrix); `reason` says what is wrong. The message reads
  /// "field 'speed_rpm' = 7000 is above the maximum speed 6000 r/min".
  FieldError(std::string field, std::string value, std::string reason, Kind kind = Kind::invalid)
      : DomainError("field '" + field + "'" + (value.empty() ? "" : " = " + value) + " " + reason, field),
        value_(std::move(value)),
        reason_(std::move(reason)),
        kind_(kind) {}
  const std::string& value() const noexcept { return value_; }
  const std::string& reason() const noexcept { return reason_; }
  Kind kind() const noexcept { return kind_; }

 private:
  std::string value_;
  std::string reason_;
  Kind kind_;
};

/// A number as an operator reads it in a message ("126", "2.5"), not std::to_string's "126.000000".
std::string figure(double value);

}  // namespace server::app
