#include "rover/bench/common/interrupt.h"

#include <signal.h>

#include <atomic>
#include <csignal>

namespace rover::bench {
namespace {

std::atomic<int> g_pending{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler needs a lock-free atomic");

extern "C" void OnInterrupt(int sig) {
  int none = 0;
  if (!g_pending.compare_exchange_strong(none, sig)) {
    // The second signal: the default action, now (async-signal-safe calls only).
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, nullptr);
    raise(sig);
  }
}

}  // namespace

void InstallInterruptHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // interrupted system calls go on; the loop notices the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int PendingInterrupt() { return g_pending.load(std::memory_order_relaxed); }

std::string SignalName(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

void ThrowIfInterrupted(const char* what) {
  if (const int sig = PendingInterrupt(); sig != 0) throw Interrupted(sig, what);
}

}  // namespace rover::bench
