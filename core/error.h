// Errors that the user can fix: bad files, bad flags, bad values.
// The command line maps InputError to exit code 2; anything else is a bug.
#pragma once
#include <stdexcept>
#include <string>

namespace fdof {

// `where` names the file or flag, `item` the part of it (an accessor, a line, a material),
// `why` the reason. what() reads "where: item: why".
struct InputError : std::runtime_error {
  InputError(const std::string& where, const std::string& item, const std::string& why)
      : std::runtime_error(where + (item.empty() ? "" : ": " + item) + ": " + why) {}
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Warnings go to a sink the caller owns (stderr for the CLI, a panel in the viewer).
using WarningSink = void (*)(const std::string& message);
void warn(const std::string& message);
void set_warning_sink(WarningSink sink);  // nullptr restores the default (stderr)

}  // namespace fdof
