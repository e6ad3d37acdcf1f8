// Ctrl-C (SIGINT) and SIGTERM as a request to stop: the handler only records the signal, the
// closed loop checks for it every step and throws Interrupted, and the staged outputs
// (rover/bench/common/output_dir.h) unwind without leaving anything half-written. A second
// signal of either kind ends the process at once (the next command cleans its staging).
#ifndef ROVER_BENCH_COMMON_INTERRUPT_H_
#define ROVER_BENCH_COMMON_INTERRUPT_H_

#include <stdexcept>
#include <string>

namespace rover::bench {

// Installs the handlers for SIGINT and SIGTERM (idempotent).
void InstallInterruptHandlers();
// The signal received since the handlers were installed (SIGINT or SIGTERM), or 0.
int PendingInterrupt();
// "SIGINT", "SIGTERM", or "signal N".
std::string SignalName(int signal);

// What unwinds a command stopped by a signal; the command exits 128 + signal().
class Interrupted : public std::runtime_error {
 public:
  // `what`: what was stopped and what is kept, for the one line the command prints.
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Throws Interrupted (saying `what` was stopped) when a signal is pending.
void ThrowIfInterrupted(const char* what);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_INTERRUPT_H_
