// The error every reader and parser of user input throws (scenario files, --set, DEMs, point
// clouds, flags): the command exits with code 2 and prints the message, which names the file,
// the key or line:column, what was expected and what was found (docs/cli.md#exit-codes).
//
// It lives here, below bench/, so that scenarios/ and bench/ share one error type without a
// dependency cycle (rover/bench/common/input_error.h forwards to it as rover::bench::InputError).
#ifndef ROVER_SCENARIOS_INPUT_ERROR_H_
#define ROVER_SCENARIOS_INPUT_ERROR_H_

#include <stdexcept>
#include <string>

namespace rover {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace rover

#endif  // ROVER_SCENARIOS_INPUT_ERROR_H_
