#include "rover/bench/common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <system_error>

namespace rover::bench {

namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& temporary)>& write) {
  static std::atomic<uint64_t> counter{0};
  const fs::path temporary =
      path.parent_path() / ("." + path.filename().string() + ".tmp-" +
                            std::to_string(::getpid()) + "-" + std::to_string(++counter));
  try {
    write(temporary);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw std::runtime_error("cannot rename " + temporary.string() + " to " + path.string() +
                             ": " + ec.message());
  }
}

}  // namespace rover::bench
