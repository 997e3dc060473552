// Exceptions thrown at the library's API boundary (configuration, files, bad input).
#pragma once

#include <stdexcept>
#include <string>

namespace rgbdvio {

/// Base of every exception the library throws. The message names the file, line or field
/// at fault and what was expected there.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A configuration value is missing, malformed or out of range.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A data file or folder is missing, unreadable or corrupt.
class DataError : public Error {
 public:
  using Error::Error;
};

/// Input handed to a function violates its contract (NaN, wrong order, wrong size).
class InputError : public Error {
 public:
  using Error::Error;
};

}  // namespace rgbdvio
