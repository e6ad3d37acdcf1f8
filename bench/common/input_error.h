// The error every reader and parser of user input throws: exit code 2, one message naming the
// file, key or line:column, what was expected and what was found.
#ifndef ROVER_BENCH_COMMON_INPUT_ERROR_H_
#define ROVER_BENCH_COMMON_INPUT_ERROR_H_

#include <stdexcept>
#include <string>

namespace rover::bench {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_INPUT_ERROR_H_
