// A file written whole or not at all: what a reader finds at a path is either the old file or
// the complete new one, never a half-written one (a full disk, a crash, a libtiff error).
#ifndef ROVER_BENCH_COMMON_ATOMIC_FILE_H_
#define ROVER_BENCH_COMMON_ATOMIC_FILE_H_

#include <filesystem>
#include <functional>

namespace rover::bench {

// `write` fills a temporary file beside `path` (hidden: ".<name>.tmp-<pid>-<n>"), throwing on
// any failure; the temporary then replaces `path` in one rename. On a failure of either the
// temporary is removed and the error goes on (a rename failure as std::runtime_error naming
// both paths).
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temporary)>& write);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_ATOMIC_FILE_H_
