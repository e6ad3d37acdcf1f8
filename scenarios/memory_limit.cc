#include "rover/scenarios/memory_limit.h"

#include <atomic>
#include <cmath>
#include <cstdio>

#include "rover/scenarios/input_error.h"

namespace rover {
namespace {

std::atomic<int64_t> limit{kDefaultInputMemoryLimit};

}  // namespace

int64_t InputMemoryLimit() { return limit.load(std::memory_order_relaxed); }

void SetInputMemoryLimit(int64_t bytes) { limit.store(bytes, std::memory_order_relaxed); }

std::string MegabytesText(double bytes) {
  if (!std::isfinite(bytes)) return "unbounded";
  char text[32];
  std::snprintf(text, sizeof(text), "%.0f MB", std::ceil(bytes / (1 << 20)));
  return text;
}

void CheckInputMemory(const std::string& where, const std::string& what, double bytes) {
  const double allowed = static_cast<double>(InputMemoryLimit());
  if (bytes <= allowed) return;  // false for NaN too
  throw InputError(where + ": " + what + " would take about " + MegabytesText(bytes) +
                   " of memory, more than the " + MegabytesText(allowed) +
                   " one input may take");
}

}  // namespace rover
