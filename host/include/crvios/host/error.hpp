// Errors the host reports to its user. Every message names where the problem
// is (a file, a line, a JSON path) and what was expected, so that a user can
// fix the input without reading code.
#pragma once

#include <stdexcept>
#include <string>

namespace crvios {

/// An error in user input: a file, a profile, a dataset, a command line.
/// what() is the complete message shown to the user.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}

  /// "<file>:<line>: <message>" (line omitted when 0).
  static InputError at(const std::string& file, long line, const std::string& message) {
    return InputError(line > 0 ? file + ":" + std::to_string(line) + ": " + message : file + ": " + message);
  }
};

/// An output file could not be written (disk full, file size limit): the
/// run stops; what was written before stays whole.
class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& message) : std::runtime_error(message) {}
};

/// An error of a plugin (refused to load, failed a call).
class PluginError : public std::runtime_error {
 public:
  explicit PluginError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace crvios
