#include "rover/bench/io/point_cloud.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "rover/bench/common/atomic_file.h"
#include "rover/bench/common/input_error.h"
#include "rover/scenarios/memory_limit.h"
#include "rover/core/number_text.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Errors. Every message starts with the file, then the line ("file:12: ") or the byte offset.

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

[[noreturn]] void FailAtLine(const fs::path& path, int64_t line, const std::string& what) {
  throw InputError(path.string() + ":" + std::to_string(line) + ": " + what);
}

[[noreturn]] void FailAtByte(const fs::path& path, uint64_t offset, const std::string& what) {
  throw InputError(path.string() + ": byte offset " + std::to_string(offset) + ": " + what);
}

// A token as it appears in a message: quoted, cut at 40 characters, non-printables as '?'.
std::string Quote(std::string_view token) {
  constexpr size_t kMax = 40;
  std::string out = "'";
  for (size_t i = 0; i < token.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ' ';
    out += n;
  }
  return out.empty() ? "none" : out;
}

bool IsTimeName(std::string_view name) {
  return name == "t" || name == "time" || name == "timestamp";
}

// ---------------------------------------------------------------------------------------------
// The whole file in memory: mapped when possible (no copy, the page cache is used as it is),
// else read in one go.

class FileBuffer {
 public:
  FileBuffer() = default;
  FileBuffer(const FileBuffer&) = delete;
  FileBuffer& operator=(const FileBuffer&) = delete;
  ~FileBuffer() {
    if (mapped_ != nullptr) ::munmap(mapped_, size_);
  }

  std::string_view view() const {
    return {mapped_ != nullptr ? static_cast<const char*>(mapped_) : heap_.get(), size_};
  }

  static std::unique_ptr<FileBuffer> Read(const fs::path& path);

 private:
  void* mapped_ = nullptr;
  std::unique_ptr<char[]> heap_;
  size_t size_ = 0;
};

std::unique_ptr<FileBuffer> FileBuffer::Read(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    Fail(path, "cannot read point cloud file: expected a file, found a directory");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    Fail(path, std::string("cannot open point cloud file (") + std::strerror(errno) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  auto buffer = std::make_unique<FileBuffer>();
  struct stat st = {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
    if (st.st_size == 0) Fail(path, "file is empty (expected a point cloud)");
    const size_t size = static_cast<size_t>(st.st_size);
    void* p = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p != MAP_FAILED) {
      buffer->mapped_ = p;
      buffer->size_ = size;
      return buffer;
    }
  }
  // Not mappable (a pipe, a special file): read it to the end.
  size_t capacity = S_ISREG(st.st_mode) ? static_cast<size_t>(st.st_size) + 1 : size_t{1} << 16;
  buffer->heap_ = std::make_unique_for_overwrite<char[]>(capacity);
  while (true) {
    const ssize_t got = ::read(fd, buffer->heap_.get() + buffer->size_, capacity - buffer->size_);
    if (got < 0) {
      if (errno == EINTR) continue;
      Fail(path, std::string("cannot read point cloud file (") + std::strerror(errno) + ")");
    }
    if (got == 0) break;
    buffer->size_ += static_cast<size_t>(got);
    if (buffer->size_ == capacity) {
      capacity *= 2;
      auto bigger = std::make_unique_for_overwrite<char[]>(capacity);
      std::memcpy(bigger.get(), buffer->heap_.get(), buffer->size_);
      buffer->heap_ = std::move(bigger);
    }
  }
  if (buffer->size_ == 0) Fail(path, "file is empty (expected a point cloud)");
  return buffer;
}

// ---------------------------------------------------------------------------------------------
// Text scanning.

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Lines of a buffer from a start offset, '\n' or "\r\n" terminated, numbered from first_line.
class LineReader {
 public:
  LineReader(std::string_view text, size_t start, int64_t first_line)
      : text_(text), pos_(start), next_line_(first_line) {}

  bool Next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', text_.size() - pos_);
    size_t len =
        nl ? static_cast<size_t>(static_cast<const char*>(nl) - begin) : text_.size() - pos_;
    pos_ += nl ? len + 1 : len;
    if (len > 0 && begin[len - 1] == '\r') --len;
    *line = std::string_view(begin, len);
    line_ = next_line_++;
    return true;
  }
  int64_t line() const { return line_; }    // number of the line last returned
  size_t position() const { return pos_; }  // byte offset just after it
  int64_t next_line() const { return next_line_; }

 private:
  std::string_view text_;
  size_t pos_;
  int64_t next_line_;
  int64_t line_ = 0;
};

// Splits off the next whitespace-separated token of `rest`; false when none is left.
bool NextToken(std::string_view& rest, std::string_view* token) {
  size_t i = 0;
  while (i < rest.size() && IsSpace(rest[i])) ++i;
  if (i == rest.size()) {
    rest = {};
    return false;
  }
  size_t j = i;
  while (j < rest.size() && !IsSpace(rest[j])) ++j;
  *token = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return true;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::string_view token;
  while (NextToken(line, &token)) out.push_back(token);
  return out;
}

bool IsBlank(std::string_view line) { return std::all_of(line.begin(), line.end(), IsSpace); }

// A decimal number as text files write it: optional sign, digits, fraction, exponent, or
// nan/inf/infinity. The whole token must be consumed.
bool ParseNumber(std::string_view token, double* value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+') {
    ++begin;
    if (begin != end && *begin == '-') return false;
  }
  if (begin == end) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {  // overflow -> +-inf, underflow -> 0
    const std::string copy(begin, end);
    *value = std::strtod(copy.c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

bool ParseInt(std::string_view token, int64_t* value) {
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end && !token.empty();
}

// ---------------------------------------------------------------------------------------------
// Binary scalars and the point extraction loop shared by the binary readers.

enum class Scalar : uint8_t { kI8, kU8, kI16, kU16, kI32, kU32, kI64, kU64, kF32, kF64 };

size_t ScalarSize(Scalar s) {
  switch (s) {
    case Scalar::kI8:
    case Scalar::kU8:
      return 1;
    case Scalar::kI16:
    case Scalar::kU16:
      return 2;
    case Scalar::kI32:
    case Scalar::kU32:
    case Scalar::kF32:
      return 4;
    case Scalar::kI64:
    case Scalar::kU64:
    case Scalar::kF64:
      return 8;
  }
  return 0;
}

bool IsInteger(Scalar s) { return s != Scalar::kF32 && s != Scalar::kF64; }

template <typename T, bool kSwap>
inline T Raw(const unsigned char* p) {
  std::array<unsigned char, sizeof(T)> b;
  std::memcpy(b.data(), p, sizeof(T));
  if constexpr (kSwap) std::reverse(b.begin(), b.end());
  return std::bit_cast<T>(b);
}

template <bool kSwap>
inline double Load(const unsigned char* p, Scalar s) {
  switch (s) {
    case Scalar::kI8:
      return static_cast<double>(Raw<int8_t, kSwap>(p));
    case Scalar::kU8:
      return static_cast<double>(Raw<uint8_t, kSwap>(p));
    case Scalar::kI16:
      return static_cast<double>(Raw<int16_t, kSwap>(p));
    case Scalar::kU16:
      return static_cast<double>(Raw<uint16_t, kSwap>(p));
    case Scalar::kI32:
      return static_cast<double>(Raw<int32_t, kSwap>(p));
    case Scalar::kU32:
      return static_cast<double>(Raw<uint32_t, kSwap>(p));
    case Scalar::kI64:
      return static_cast<double>(Raw<int64_t, kSwap>(p));
    case Scalar::kU64:
      return static_cast<double>(Raw<uint64_t, kSwap>(p));
    case Scalar::kF32:
      return static_cast<double>(Raw<float, kSwap>(p));
    case Scalar::kF64:
      return Raw<double, kSwap>(p);
  }
  return 0.0;
}

// Asks for transparent huge pages on a large buffer before it is first written: first-touch
// page faults otherwise dominate reading a big cloud (320 MB of points for 10 million).
void AdviseHugePages(void* data, size_t bytes) {
  constexpr uintptr_t kHuge = uintptr_t{1} << 21;
  if (bytes < 4 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = reinterpret_cast<uintptr_t>(data) + bytes;
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// The memory of `points` declared points (and `buffer` bytes decoded first), checked against
// the input memory limit before anything is allocated: a binary header may declare as many
// points as the data has bytes, and binary_compressed 88 times more.
void CheckPointsMemory(const fs::path& path, uint64_t points, uint64_t buffer = 0) {
  CheckInputMemory(path.string(), std::to_string(points) + " points",
                   static_cast<double>(points) * sizeof(rover::Point) +
                       static_cast<double>(buffer));
}

void ReservePoints(size_t n, PointCloud* cloud) {
  const size_t before = cloud->points.capacity();
  cloud->points.reserve(cloud->points.size() + n);
  if (cloud->points.capacity() != before) {
    AdviseHugePages(cloud->points.data(), cloud->points.capacity() * sizeof(rover::Point));
  }
}

inline void AddPoint(const rover::Point& p, PointCloud* cloud) {
  ++cloud->stats.points_read;
  if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.t)) {
    cloud->points.push_back(p);
  } else {
    ++cloud->stats.dropped_nonfinite;
  }
}

// Where one value of every point lies: point i's value is at base + i * stride.
struct Column {
  const unsigned char* base = nullptr;
  size_t stride = 0;
  Scalar type = Scalar::kF32;
};

template <bool kSwap>
void AppendColumns(int64_t n, const Column& cx, const Column& cy, const Column& cz,
                   const Column* ct, PointCloud* cloud) {
  ReservePoints(static_cast<size_t>(n), cloud);
  for (int64_t i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i);
    rover::Point p;
    p.x = Load<kSwap>(cx.base + k * cx.stride, cx.type);
    p.y = Load<kSwap>(cy.base + k * cy.stride, cy.type);
    p.z = Load<kSwap>(cz.base + k * cz.stride, cz.type);
    if (ct != nullptr) p.t = Load<kSwap>(ct->base + k * ct->stride, ct->type);
    AddPoint(p, cloud);
  }
}

void AppendColumns(bool swap, int64_t n, const Column& cx, const Column& cy, const Column& cz,
                   const Column* ct, PointCloud* cloud) {
  if (swap) {
    AppendColumns<true>(n, cx, cy, cz, ct, cloud);
  } else {
    AppendColumns<false>(n, cx, cy, cz, ct, cloud);
  }
}

constexpr bool kLittleEndianHost = std::endian::native == std::endian::little;

// ---------------------------------------------------------------------------------------------
// LZF (liblzf's format, as PCD binary_compressed uses it). The stream is a sequence of
//   000LLLLL                          literal run: the next L + 1 bytes are copied
//   LLLooooo oooooooo                 back-reference of L + 2 bytes (L in 1..6)
//   111ooooo LLLLLLLL oooooooo        back-reference of L + 9 bytes
// where the reference starts o + 1 bytes before the current end of the output.

void LzfDecompress(const unsigned char* in, size_t in_size, unsigned char* out, size_t out_size,
                   const fs::path& path, uint64_t in_offset) {
  size_t ip = 0;
  size_t op = 0;
  auto fail = [&](size_t at, const std::string& what) {
    FailAtByte(path, in_offset + at, "corrupt binary_compressed (LZF) data: " + what);
  };
  while (ip < in_size) {
    const size_t at = ip;
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const size_t len = ctrl + 1;
      if (len > in_size - ip) {
        fail(at, "literal run of " + std::to_string(len) + " bytes, but only " +
                     std::to_string(in_size - ip) + " compressed bytes are left");
      }
      if (len > out_size - op) {
        fail(at, "literal run of " + std::to_string(len) +
                     " bytes overflows the declared uncompressed size " + std::to_string(out_size));
      }
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
    } else {
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) fail(at, "back-reference cut off by the end of the data");
        len += in[ip++];
      }
      if (ip >= in_size) fail(at, "back-reference cut off by the end of the data");
      const size_t distance = ((ctrl & 0x1fu) << 8) + in[ip++] + 1;
      len += 2;
      if (distance > op) {
        fail(at, "back-reference " + std::to_string(distance) + " bytes back, but only " +
                     std::to_string(op) + " bytes are decoded");
      }
      if (len > out_size - op) {
        fail(at, "back-reference of " + std::to_string(len) +
                     " bytes overflows the declared uncompressed size " + std::to_string(out_size));
      }
      unsigned char* dst = out + op;
      const unsigned char* src = dst - distance;
      if (distance >= len) {
        std::memcpy(dst, src, len);
      } else {
        for (size_t k = 0; k < len; ++k) dst[k] = src[k];  // overlapping: repeats a pattern
      }
      op += len;
    }
  }
  if (op != out_size) {
    fail(in_size, "decodes to " + std::to_string(op) + " bytes, expected the declared " +
                      std::to_string(out_size));
  }
}

// ---------------------------------------------------------------------------------------------
// PCD.

struct PcdField {
  std::string name;
  Scalar type = Scalar::kF32;
  size_t size = 0;
  size_t count = 1;
  size_t offset = 0;       // byte offset in a row-major point
  size_t first_value = 0;  // index of its first value on an ascii data line
};

struct PcdHeader {
  std::vector<PcdField> fields;
  int64_t points = 0;
  std::string data;
  size_t data_offset = 0;  // first byte after the DATA line
  int64_t data_line = 0;   // number of the first line after the DATA line
  size_t point_step = 0;   // bytes per row-major point
  size_t values_per_point = 0;
  int x = -1, y = -1, z = -1, t = -1;  // field indexes
};

struct KeywordLine {
  int64_t line = 0;  // 0: absent
  std::vector<std::string_view> values;
};

PcdHeader ParsePcdHeader(const fs::path& path, std::string_view text) {
  KeywordLine version, fields, size, type, count, width, height, viewpoint, points, data;
  struct Keyword {
    std::string_view name;
    KeywordLine* slot;
  };
  const std::array<Keyword, 10> keywords = {{{"VERSION", &version},
                                             {"FIELDS", &fields},
                                             {"SIZE", &size},
                                             {"TYPE", &type},
                                             {"COUNT", &count},
                                             {"WIDTH", &width},
                                             {"HEIGHT", &height},
                                             {"VIEWPOINT", &viewpoint},
                                             {"POINTS", &points},
                                             {"DATA", &data}}};
  LineReader lines(text, 0, 1);
  std::string_view line;
  while (data.line == 0) {
    if (!lines.Next(&line)) {
      Fail(path, "PCD header ends at line " + std::to_string(lines.line()) +
                     " without a DATA line (expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, "
                     "HEIGHT, VIEWPOINT, POINTS, DATA)");
    }
    std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const Keyword* keyword = nullptr;
    for (const Keyword& k : keywords) {
      if (k.name == tokens[0]) keyword = &k;
    }
    if (keyword == nullptr) {
      FailAtLine(path, lines.line(),
                 "unknown PCD header keyword " + Quote(tokens[0]) +
                     " (expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, "
                     "POINTS or DATA)");
    }
    if (keyword->slot->line != 0) {
      FailAtLine(path, lines.line(),
                 "duplicate " + std::string(keyword->name) + " line (first on line " +
                     std::to_string(keyword->slot->line) + ")");
    }
    if (tokens.size() < 2) {
      FailAtLine(path, lines.line(),
                 std::string(keyword->name) + " has no value (expected at least one)");
    }
    keyword->slot->line = lines.line();
    keyword->slot->values.assign(tokens.begin() + 1, tokens.end());
  }

  PcdHeader h;
  h.data_offset = lines.position();
  h.data_line = lines.next_line();
  const std::string_view mode = data.values[0];
  if (data.values.size() != 1 ||
      (mode != "ascii" && mode != "binary" && mode != "binary_compressed")) {
    std::vector<std::string> found(data.values.begin(), data.values.end());
    FailAtLine(
        path, data.line,
        "expected DATA ascii, binary or binary_compressed, found DATA " + Quote(Join(found)));
  }
  h.data = std::string(mode);
  if (version.line != 0 && version.values.size() != 1) {
    FailAtLine(path, version.line,
               "expected one VERSION value (0.7), found " + std::to_string(version.values.size()));
  }
  for (const auto& [name, slot] : {std::pair<const char*, KeywordLine*>{"FIELDS", &fields},
                                   {"SIZE", &size},
                                   {"TYPE", &type},
                                   {"WIDTH", &width}}) {
    if (slot->line == 0) Fail(path, std::string("PCD header has no ") + name + " line");
  }
  const size_t n_fields = fields.values.size();
  auto check_arity = [&](const KeywordLine& k, const char* name) {
    if (k.line != 0 && k.values.size() != n_fields) {
      FailAtLine(path, k.line,
                 std::string(name) + " lists " + std::to_string(k.values.size()) +
                     " values, expected " + std::to_string(n_fields) + " (one per field on line " +
                     std::to_string(fields.line) + ")");
    }
  };
  check_arity(size, "SIZE");
  check_arity(type, "TYPE");
  check_arity(count, "COUNT");

  std::vector<std::string> names;
  h.fields.resize(n_fields);
  for (size_t i = 0; i < n_fields; ++i) {
    PcdField& f = h.fields[i];
    f.name = std::string(fields.values[i]);
    names.push_back(f.name);
    int64_t sz = 0;
    if (!ParseInt(size.values[i], &sz) || (sz != 1 && sz != 2 && sz != 4 && sz != 8)) {
      FailAtLine(path, size.line,
                 "field " + Quote(f.name) + ": expected SIZE 1, 2, 4 or 8, found " +
                     Quote(size.values[i]));
    }
    f.size = static_cast<size_t>(sz);
    const std::string_view ty = type.values[i];
    if (ty == "F" && (sz == 4 || sz == 8)) {
      f.type = sz == 4 ? Scalar::kF32 : Scalar::kF64;
    } else if (ty == "I" || ty == "U") {
      const bool u = ty == "U";
      f.type = sz == 1   ? (u ? Scalar::kU8 : Scalar::kI8)
               : sz == 2 ? (u ? Scalar::kU16 : Scalar::kI16)
               : sz == 4 ? (u ? Scalar::kU32 : Scalar::kI32)
                         : (u ? Scalar::kU64 : Scalar::kI64);
    } else if (ty == "F") {
      FailAtLine(path, type.line,
                 "field " + Quote(f.name) + ": TYPE F needs SIZE 4 or 8, found SIZE " +
                     std::to_string(sz));
    } else {
      FailAtLine(path, type.line,
                 "field " + Quote(f.name) + ": expected TYPE I, U or F, found " + Quote(ty));
    }
    if (count.line != 0) {
      int64_t c = 0;
      if (!ParseInt(count.values[i], &c) || c < 1) {
        FailAtLine(
            path, count.line,
            "field " + Quote(f.name) + ": expected a COUNT >= 1, found " + Quote(count.values[i]));
      }
      f.count = static_cast<size_t>(c);
    }
    f.offset = h.point_step;
    f.first_value = h.values_per_point;
    // A huge COUNT must not wrap the step to 0 or put an offset outside the point.
    size_t field_bytes = 0;
    if (__builtin_mul_overflow(f.size, f.count, &field_bytes) ||
        __builtin_add_overflow(h.point_step, field_bytes, &h.point_step) ||
        __builtin_add_overflow(h.values_per_point, f.count, &h.values_per_point)) {
      FailAtLine(path, count.line,
                 "field " + Quote(f.name) + ": COUNT " + std::to_string(f.count) +
                     " makes a point larger than 2^64 bytes (expected SIZE x COUNT summed over "
                     "the fields to fit in 64 bits)");
    }
    if (f.name == "x" && h.x < 0) h.x = static_cast<int>(i);
    if (f.name == "y" && h.y < 0) h.y = static_cast<int>(i);
    if (f.name == "z" && h.z < 0) h.z = static_cast<int>(i);
    if (IsTimeName(f.name) && h.t < 0) h.t = static_cast<int>(i);
  }
  for (const auto& [axis, index] :
       {std::pair<const char*, int>{"x", h.x}, {"y", h.y}, {"z", h.z}}) {
    if (index < 0) {
      FailAtLine(path, fields.line,
                 std::string("FIELDS has no '") + axis + "' field (expected x, y and z; found " +
                     Join(names) + ")");
    }
  }

  auto parse_dimension = [&](const KeywordLine& k, const char* name) -> int64_t {
    int64_t v = 0;
    if (k.values.size() != 1 || !ParseInt(k.values[0], &v) || v < 0) {
      FailAtLine(path, k.line,
                 std::string("expected ") + name + " to be one integer >= 0, found " +
                     Quote(k.values.empty() ? std::string_view() : k.values[0]));
    }
    return v;
  };
  const int64_t w = parse_dimension(width, "WIDTH");
  const int64_t hgt = height.line != 0 ? parse_dimension(height, "HEIGHT") : 1;
  if (hgt != 0 && w > std::numeric_limits<int64_t>::max() / hgt) {
    FailAtLine(path, width.line, "WIDTH * HEIGHT overflows");
  }
  h.points = w * hgt;
  if (points.line != 0) {
    const int64_t p = parse_dimension(points, "POINTS");
    if (p != h.points) {
      FailAtLine(path, points.line,
                 "POINTS " + std::to_string(p) +
                     " does not match WIDTH * HEIGHT = " + std::to_string(w) + " * " +
                     std::to_string(hgt) + " = " + std::to_string(h.points));
    }
  }
  if (viewpoint.line != 0) {
    double v = 0.0;
    bool ok = viewpoint.values.size() == 7;
    for (std::string_view tok : viewpoint.values) ok = ok && ParseNumber(tok, &v);
    if (!ok) {
      FailAtLine(path, viewpoint.line,
                 "expected VIEWPOINT tx ty tz qw qx qy qz (7 numbers), found " +
                     std::to_string(viewpoint.values.size()) + " values");
    }
  }
  return h;
}

void ReadPcdAscii(const fs::path& path, std::string_view text, const PcdHeader& h,
                  PointCloud* cloud) {
  const size_t ix = h.fields[h.x].first_value;
  const size_t iy = h.fields[h.y].first_value;
  const size_t iz = h.fields[h.z].first_value;
  const size_t it = h.t >= 0 ? h.fields[h.t].first_value : std::numeric_limits<size_t>::max();
  const size_t remaining = text.size() - h.data_offset;
  ReservePoints(std::min(static_cast<size_t>(h.points), remaining / 6 + 1), cloud);
  LineReader lines(text, h.data_offset, h.data_line);
  std::string_view line;
  int64_t n = 0;
  while (lines.Next(&line)) {
    if (IsBlank(line)) continue;
    if (n == h.points) {
      FailAtLine(path, lines.line(),
                 "data line beyond the " + std::to_string(h.points) +
                     " points of the header (POINTS " + std::to_string(h.points) + ")");
    }
    rover::Point p;
    size_t k = 0;
    std::string_view rest = line;
    std::string_view token;
    while (NextToken(rest, &token)) {
      double* slot = k == ix ? &p.x : k == iy ? &p.y : k == iz ? &p.z : k == it ? &p.t : nullptr;
      if (slot != nullptr && !ParseNumber(token, slot)) {
        const char* field = slot == &p.x ? "x" : slot == &p.y ? "y" : slot == &p.z ? "z" : "t";
        FailAtLine(path, lines.line(),
                   std::string("field '") + field + "' (value " + std::to_string(k + 1) +
                       "): expected a number, found " + Quote(token));
      }
      ++k;
    }
    if (k != h.values_per_point) {
      FailAtLine(path, lines.line(),
                 "expected " + std::to_string(h.values_per_point) +
                     " values per point (one per FIELDS entry and COUNT), found " +
                     std::to_string(k));
    }
    AddPoint(p, cloud);
    ++n;
  }
  if (n != h.points) {
    Fail(path, "expected " + std::to_string(h.points) + " points (POINTS " +
                   std::to_string(h.points) + ") in the ascii data, found " + std::to_string(n) +
                   " data lines");
  }
}

std::string TruncatedMessage(const char* what, int64_t points, size_t step, size_t found) {
  return std::string("truncated ") + what + ": expected " + std::to_string(points) + " points x " +
         std::to_string(step) + " bytes = " + std::to_string(static_cast<uint64_t>(points) * step) +
         " bytes, found " + std::to_string(found) + " bytes";
}

void ReadPcdBinary(const fs::path& path, std::string_view text, const PcdHeader& h,
                   PointCloud* cloud) {
  const auto* data = reinterpret_cast<const unsigned char*>(text.data()) + h.data_offset;
  const size_t available = text.size() - h.data_offset;
  const uint64_t points = static_cast<uint64_t>(h.points);
  if (points > available / h.point_step) {
    FailAtByte(path, h.data_offset,
               TruncatedMessage("binary data", h.points, h.point_step, available));
  }
  auto column = [&](int field) {
    const PcdField& f = h.fields[field];
    return Column{data + f.offset, h.point_step, f.type};
  };
  const Column ct = h.t >= 0 ? column(h.t) : Column{};
  CheckPointsMemory(path, points);
  AppendColumns(!kLittleEndianHost, h.points, column(h.x), column(h.y), column(h.z),
                h.t >= 0 ? &ct : nullptr, cloud);
}

void ReadPcdCompressed(const fs::path& path, std::string_view text, const PcdHeader& h,
                       PointCloud* cloud) {
  if (h.points == 0) return;
  const auto* data = reinterpret_cast<const unsigned char*>(text.data()) + h.data_offset;
  const size_t available = text.size() - h.data_offset;
  if (available < 8) {
    FailAtByte(path, h.data_offset,
               "truncated binary_compressed data: expected the 8-byte compressed/uncompressed "
               "size header, found " +
                   std::to_string(available) + " bytes");
  }
  const uint32_t compressed = Raw<uint32_t, !kLittleEndianHost>(data);
  const uint32_t uncompressed = Raw<uint32_t, !kLittleEndianHost>(data + 4);
  uint64_t expected = 0;
  if (__builtin_mul_overflow(static_cast<uint64_t>(h.points), h.point_step, &expected)) {
    FailAtByte(path, h.data_offset,
               "binary_compressed data of " + std::to_string(h.points) + " points x " +
                   std::to_string(h.point_step) + " bytes: more than 2^64 bytes");
  }
  if (uncompressed != expected) {
    FailAtByte(path, h.data_offset + 4,
               "binary_compressed uncompressed size is " + std::to_string(uncompressed) +
                   " bytes, expected " + std::to_string(h.points) + " points x " +
                   std::to_string(h.point_step) + " bytes = " + std::to_string(expected));
  }
  if (compressed > available - 8) {
    FailAtByte(path, h.data_offset + 8,
               "truncated binary_compressed data: header says " + std::to_string(compressed) +
                   " compressed bytes (for " + std::to_string(h.points) + " points), found " +
                   std::to_string(available - 8) + " bytes");
  }
  // LZF expands at most 264 / 3 = 88 times (a 3-byte back-reference of 264 bytes): refuse a
  // size no stream of this length can reach before allocating it.
  if (expected / 88 > compressed) {
    FailAtByte(path, h.data_offset,
               "corrupt binary_compressed data: " + std::to_string(compressed) +
                   " compressed bytes cannot decode to the " + std::to_string(expected) +
                   " bytes of " + std::to_string(h.points) + " points");
  }
  CheckPointsMemory(path, static_cast<uint64_t>(h.points), expected);
  const auto raw = std::make_unique_for_overwrite<unsigned char[]>(expected);
  AdviseHugePages(raw.get(), expected);
  LzfDecompress(data + 8, compressed, raw.get(), expected, path, h.data_offset + 8);
  // Column-major: field f's values for all points, one after the other, then field f + 1.
  auto column = [&](int field) {
    const PcdField& f = h.fields[field];
    return Column{raw.get() + static_cast<size_t>(h.points) * f.offset, f.size * f.count, f.type};
  };
  const Column ct = h.t >= 0 ? column(h.t) : Column{};
  AppendColumns(!kLittleEndianHost, h.points, column(h.x), column(h.y), column(h.z),
                h.t >= 0 ? &ct : nullptr, cloud);
}

void ReadPcd(const fs::path& path, std::string_view text, PointCloud* cloud) {
  const PcdHeader h = ParsePcdHeader(path, text);
  cloud->stats.format = "pcd-" + h.data;
  cloud->stats.has_time = h.t >= 0;
  if (h.data == "ascii") {
    ReadPcdAscii(path, text, h, cloud);
  } else if (h.data == "binary") {
    ReadPcdBinary(path, text, h, cloud);
  } else {
    ReadPcdCompressed(path, text, h, cloud);
  }
}

// ---------------------------------------------------------------------------------------------
// PLY.

struct PlyProperty {
  std::string name;
  bool is_list = false;
  Scalar type = Scalar::kF32;       // of the value, or of the list items
  Scalar count_type = Scalar::kU8;  // of a list's length
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  int64_t line = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kLittle, kBig };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::string format_name;
  std::vector<PlyElement> elements;
  size_t vertex = 0;  // index of element vertex
  size_t data_offset = 0;
  int64_t data_line = 0;
  int x = -1, y = -1, z = -1, t = -1;  // property indexes in the vertex element
};

bool ParsePlyType(std::string_view name, Scalar* type) {
  struct Name {
    std::string_view name;
    Scalar type;
  };
  static constexpr std::array<Name, 16> kNames = {{{"char", Scalar::kI8},
                                                   {"int8", Scalar::kI8},
                                                   {"uchar", Scalar::kU8},
                                                   {"uint8", Scalar::kU8},
                                                   {"short", Scalar::kI16},
                                                   {"int16", Scalar::kI16},
                                                   {"ushort", Scalar::kU16},
                                                   {"uint16", Scalar::kU16},
                                                   {"int", Scalar::kI32},
                                                   {"int32", Scalar::kI32},
                                                   {"uint", Scalar::kU32},
                                                   {"uint32", Scalar::kU32},
                                                   {"float", Scalar::kF32},
                                                   {"float32", Scalar::kF32},
                                                   {"double", Scalar::kF64},
                                                   {"float64", Scalar::kF64}}};
  for (const Name& n : kNames) {
    if (n.name == name) {
      *type = n.type;
      return true;
    }
  }
  return false;
}

constexpr const char* kPlyTypes =
    "char, uchar, short, ushort, int, uint, float, double or int8, uint8, int16, uint16, int32, "
    "uint32, float32, float64";

PlyHeader ParsePlyHeader(const fs::path& path, std::string_view text) {
  LineReader lines(text, 0, 1);
  std::string_view line;
  lines.Next(&line);
  if (line != "ply") {
    FailAtLine(path, 1, "expected the PLY magic line 'ply', found " + Quote(line));
  }
  PlyHeader h;
  bool have_format = false;
  while (true) {
    if (!lines.Next(&line)) {
      Fail(path, "PLY header ends at line " + std::to_string(lines.line()) +
                     " without an end_header line");
    }
    std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      if (tokens.size() != 3 || tokens[2] != "1.0" ||
          (tokens[1] != "ascii" && tokens[1] != "binary_little_endian" &&
           tokens[1] != "binary_big_endian")) {
        FailAtLine(path, lines.line(),
                   "expected 'format ascii|binary_little_endian|binary_big_endian 1.0', found " +
                       Quote(line));
      }
      h.format_name = std::string(tokens[1]);
      h.format = tokens[1] == "ascii"                  ? PlyFormat::kAscii
                 : tokens[1] == "binary_little_endian" ? PlyFormat::kLittle
                                                       : PlyFormat::kBig;
      have_format = true;
    } else if (keyword == "element") {
      PlyElement e;
      if (tokens.size() != 3 || !ParseInt(tokens[2], &e.count) || e.count < 0) {
        FailAtLine(path, lines.line(),
                   "expected 'element <name> <count>' with a count >= 0, found " + Quote(line));
      }
      e.name = std::string(tokens[1]);
      e.line = lines.line();
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (h.elements.empty()) {
        FailAtLine(path, lines.line(), "property before any element line");
      }
      PlyProperty p;
      bool ok = false;
      if (tokens.size() == 3) {
        ok = ParsePlyType(tokens[1], &p.type);
        p.name = std::string(tokens[2]);
      } else if (tokens.size() == 5 && tokens[1] == "list") {
        ok = ParsePlyType(tokens[2], &p.count_type) && IsInteger(p.count_type) &&
             ParsePlyType(tokens[3], &p.type);
        p.is_list = true;
        p.name = std::string(tokens[4]);
      }
      if (!ok) {
        FailAtLine(path, lines.line(),
                   std::string("expected 'property <type> <name>' or 'property list "
                               "<integer type> <type> <name>' with types ") +
                       kPlyTypes + ", found " + Quote(line));
      }
      h.elements.back().properties.push_back(std::move(p));
    } else {
      FailAtLine(path, lines.line(),
                 "unknown PLY header keyword " + Quote(keyword) +
                     " (expected format, comment, obj_info, element, property or end_header)");
    }
  }
  h.data_offset = lines.position();
  h.data_line = lines.next_line();
  if (!have_format) Fail(path, "PLY header has no format line");
  auto vertex = std::find_if(h.elements.begin(), h.elements.end(),
                             [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == h.elements.end()) Fail(path, "PLY header declares no 'element vertex'");
  h.vertex = static_cast<size_t>(vertex - h.elements.begin());
  std::vector<std::string> names;
  for (size_t i = 0; i < vertex->properties.size(); ++i) {
    const PlyProperty& p = vertex->properties[i];
    names.push_back(p.name);
    if (p.is_list) continue;
    const int index = static_cast<int>(i);
    if (p.name == "x" && h.x < 0) h.x = index;
    if (p.name == "y" && h.y < 0) h.y = index;
    if (p.name == "z" && h.z < 0) h.z = index;
    if (IsTimeName(p.name) && h.t < 0) h.t = index;
  }
  for (const auto& [axis, index] :
       {std::pair<const char*, int>{"x", h.x}, {"y", h.y}, {"z", h.z}}) {
    if (index < 0) {
      FailAtLine(path, vertex->line,
                 std::string("element vertex has no scalar property '") + axis +
                     "' (expected x, y and z; found " + Join(names) + ")");
    }
  }
  return h;
}

void ReadPlyAscii(const fs::path& path, std::string_view text, const PlyHeader& h,
                  PointCloud* cloud) {
  LineReader lines(text, h.data_offset, h.data_line);
  std::string_view line;
  auto next_line = [&](const PlyElement& e, int64_t i) {
    do {
      if (!lines.Next(&line)) {
        Fail(path, "element " + e.name + " declares " + std::to_string(e.count) +
                       " entries, the file ends after " + std::to_string(i) +
                       " (expected one line per entry)");
      }
    } while (IsBlank(line));
  };
  for (size_t ei = 0; ei < h.vertex; ++ei) {  // elements before the vertices: skip their lines
    for (int64_t i = 0; i < h.elements[ei].count; ++i) next_line(h.elements[ei], i);
  }
  const PlyElement& e = h.elements[h.vertex];
  ReservePoints(std::min(static_cast<size_t>(e.count), (text.size() - h.data_offset) / 6 + 1),
                cloud);
  const size_t n_props = e.properties.size();
  for (int64_t i = 0; i < e.count; ++i) {
    next_line(e, i);
    rover::Point p;
    std::string_view rest = line;
    std::string_view token;
    for (size_t k = 0; k < n_props; ++k) {
      const PlyProperty& prop = e.properties[k];
      if (!NextToken(rest, &token)) {
        FailAtLine(path, lines.line(),
                   "vertex " + std::to_string(i) + ": expected a value for property " +
                       Quote(prop.name) + " (property " + std::to_string(k + 1) + " of " +
                       std::to_string(n_props) + "), found the end of the line");
      }
      if (prop.is_list) {
        int64_t len = 0;
        if (!ParseInt(token, &len) || len < 0) {
          FailAtLine(path, lines.line(),
                     "list property " + Quote(prop.name) + ": expected a length >= 0, found " +
                         Quote(token));
        }
        for (int64_t j = 0; j < len; ++j) {
          if (!NextToken(rest, &token)) {
            FailAtLine(path, lines.line(),
                       "list property " + Quote(prop.name) + ": expected " + std::to_string(len) +
                           " items, found " + std::to_string(j));
          }
        }
        continue;
      }
      const int ik = static_cast<int>(k);
      double* slot = ik == h.x   ? &p.x
                     : ik == h.y ? &p.y
                     : ik == h.z ? &p.z
                     : ik == h.t ? &p.t
                                 : nullptr;
      if (slot != nullptr && !ParseNumber(token, slot)) {
        FailAtLine(path, lines.line(),
                   "property " + Quote(prop.name) + ": expected a number, found " + Quote(token));
      }
    }
    if (NextToken(rest, &token)) {
      FailAtLine(path, lines.line(),
                 "vertex " + std::to_string(i) + ": expected " + std::to_string(n_props) +
                     " values (one per property), found more, starting at " + Quote(token));
    }
    AddPoint(p, cloud);
  }
  // Elements after the vertices (faces, edges, ...) are not needed: ignored.
}

// Walks one entry of an element with list properties from `pos`; stores the vertex values
// wanted (wanted[k] != nullptr) and returns the position after it.
template <bool kSwap>
size_t WalkEntry(const fs::path& path, const unsigned char* data, size_t size, size_t pos,
                 const PlyElement& e, int64_t index, double* const* wanted) {
  auto need = [&](size_t bytes) {
    if (bytes > size - pos) {
      FailAtByte(path, pos,
                 "truncated binary data in element " + e.name + " (entry " + std::to_string(index) +
                     " of " + std::to_string(e.count) + "): expected " + std::to_string(bytes) +
                     " more bytes, found " + std::to_string(size - pos));
    }
  };
  for (size_t k = 0; k < e.properties.size(); ++k) {
    const PlyProperty& p = e.properties[k];
    if (p.is_list) {
      need(ScalarSize(p.count_type));
      const double len = Load<kSwap>(data + pos, p.count_type);
      if (len < 0) {
        FailAtByte(path, pos, "list property " + Quote(p.name) + " has a negative length");
      }
      pos += ScalarSize(p.count_type);
      // Compared as a double first: a 64-bit length would overflow size_t (or the product).
      if (len * static_cast<double>(ScalarSize(p.type)) > static_cast<double>(size - pos)) {
        char items[32];
        std::snprintf(items, sizeof(items), "%.0f", len);
        FailAtByte(path, pos,
                   "truncated binary data in element " + e.name + " (entry " +
                       std::to_string(index) + " of " + std::to_string(e.count) + "): list " +
                       Quote(p.name) + " of " + items + " items, found " +
                       std::to_string(size - pos) + " bytes");
      }
      const size_t bytes = static_cast<size_t>(len) * ScalarSize(p.type);
      need(bytes);
      pos += bytes;
    } else {
      need(ScalarSize(p.type));
      if (wanted != nullptr && wanted[k] != nullptr) *wanted[k] = Load<kSwap>(data + pos, p.type);
      pos += ScalarSize(p.type);
    }
  }
  return pos;
}

template <bool kSwap>
void ReadPlyBinary(const fs::path& path, std::string_view text, const PlyHeader& h,
                   PointCloud* cloud) {
  const auto* data = reinterpret_cast<const unsigned char*>(text.data());
  const size_t size = text.size();
  size_t pos = h.data_offset;
  auto fixed_stride = [](const PlyElement& e) {
    size_t stride = 0;
    for (const PlyProperty& p : e.properties) {
      if (p.is_list) return size_t{0};
      stride += ScalarSize(p.type);
    }
    return stride;
  };
  for (size_t ei = 0; ei < h.vertex; ++ei) {  // elements before the vertices: skip them
    const PlyElement& e = h.elements[ei];
    const size_t stride = fixed_stride(e);
    if (stride > 0 || e.properties.empty()) {
      if (stride > 0 && static_cast<uint64_t>(e.count) > (size - pos) / stride) {
        FailAtByte(path, pos,
                   "truncated binary data: element " + e.name + " declares " +
                       std::to_string(e.count) + " entries x " + std::to_string(stride) +
                       " bytes, found " + std::to_string(size - pos) + " bytes");
      }
      pos += static_cast<size_t>(e.count) * stride;
    } else {
      for (int64_t i = 0; i < e.count; ++i)
        pos = WalkEntry<kSwap>(path, data, size, pos, e, i, nullptr);
    }
  }
  const PlyElement& e = h.elements[h.vertex];
  const size_t stride = fixed_stride(e);
  if (stride > 0) {
    if (static_cast<uint64_t>(e.count) > (size - pos) / stride) {
      FailAtByte(path, pos,
                 "truncated binary data: element vertex declares " + std::to_string(e.count) +
                     " vertices x " + std::to_string(stride) +
                     " bytes = " + std::to_string(static_cast<uint64_t>(e.count) * stride) +
                     " bytes, found " + std::to_string(size - pos) + " bytes");
    }
    auto column = [&](int k) {
      size_t offset = 0;
      for (int j = 0; j < k; ++j) offset += ScalarSize(e.properties[j].type);
      return Column{data + pos + offset, stride, e.properties[k].type};
    };
    const Column ct = h.t >= 0 ? column(h.t) : Column{};
    CheckPointsMemory(path, static_cast<uint64_t>(e.count));
    AppendColumns<kSwap>(e.count, column(h.x), column(h.y), column(h.z), h.t >= 0 ? &ct : nullptr,
                         cloud);
    return;
  }
  // Vertices with list properties: walk them one by one.
  std::vector<double*> wanted(e.properties.size(), nullptr);
  rover::Point p;
  wanted[h.x] = &p.x;
  wanted[h.y] = &p.y;
  wanted[h.z] = &p.z;
  if (h.t >= 0) wanted[h.t] = &p.t;
  for (int64_t i = 0; i < e.count; ++i) {
    pos = WalkEntry<kSwap>(path, data, size, pos, e, i, wanted.data());
    AddPoint(p, cloud);
  }
  // Elements after the vertices are not needed: ignored.
}

void ReadPly(const fs::path& path, std::string_view text, PointCloud* cloud) {
  const PlyHeader h = ParsePlyHeader(path, text);
  cloud->stats.format = "ply-" + h.format_name;
  cloud->stats.has_time = h.t >= 0;
  switch (h.format) {
    case PlyFormat::kAscii:
      ReadPlyAscii(path, text, h, cloud);
      break;
    case PlyFormat::kLittle:
      if constexpr (kLittleEndianHost) {
        ReadPlyBinary<false>(path, text, h, cloud);
      } else {
        ReadPlyBinary<true>(path, text, h, cloud);
      }
      break;
    case PlyFormat::kBig:
      if constexpr (kLittleEndianHost) {
        ReadPlyBinary<true>(path, text, h, cloud);
      } else {
        ReadPlyBinary<false>(path, text, h, cloud);
      }
      break;
  }
}

// ---------------------------------------------------------------------------------------------
// Text: `x y z [t]` per line, whitespace or comma separated.

void ReadText(const fs::path& path, std::string_view text, PointCloud* cloud) {
  cloud->stats.format = "xyz";
  ReservePoints(text.size() / 16 + 1, cloud);
  LineReader lines(text, 0, 1);
  std::string_view line;
  while (lines.Next(&line)) {
    size_t i = 0;
    const size_t n = line.size();
    while (i < n && IsSpace(line[i])) ++i;
    if (i == n || line[i] == '#') continue;
    std::array<double, 4> v = {0.0, 0.0, 0.0, 0.0};
    size_t count = 0;
    while (true) {
      // At the start of a field.
      if (i == n || line[i] == ',') {
        FailAtLine(path, lines.line(),
                   "empty field at column " + std::to_string(i + 1) +
                       " (expected numbers x y z [t] separated by whitespace or one comma)");
      }
      size_t j = i;
      while (j < n && !IsSpace(line[j]) && line[j] != ',') ++j;
      const std::string_view token = line.substr(i, j - i);
      if (count < 4) {
        if (!ParseNumber(token, &v[count])) {
          FailAtLine(path, lines.line(),
                     "expected a number (x y z [t]), found " + Quote(token) + " at column " +
                         std::to_string(i + 1));
        }
      }
      ++count;
      i = j;
      while (i < n && IsSpace(line[i])) ++i;
      if (i == n) break;
      if (line[i] == ',') {
        ++i;
        while (i < n && IsSpace(line[i])) ++i;
      }
    }
    if (count < 3 || count > 4) {
      FailAtLine(path, lines.line(),
                 "expected 3 or 4 numbers (x y z [t]), found " + std::to_string(count));
    }
    if (count == 4) cloud->stats.has_time = true;
    AddPoint(rover::Point{v[0], v[1], v[2], v[3]}, cloud);
  }
  if (cloud->stats.points_read == 0) {
    Fail(path, "no points: expected lines 'x y z [t]', found only blank and comment lines");
  }
}

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// ---------------------------------------------------------------------------------------------
// Writing.

void PutLittle(unsigned char* out, uint64_t bits, size_t bytes) {
  for (size_t i = 0; i < bytes; ++i) out[i] = static_cast<unsigned char>(bits >> (8 * i));
}

}  // namespace

PointCloud ReadPointCloud(const std::filesystem::path& path) {
  const std::unique_ptr<FileBuffer> file = FileBuffer::Read(path);
  return ParsePointCloud(file->view(), path);
}

PointCloud ParsePointCloud(std::string_view text, const std::filesystem::path& path) {
  if (text.empty()) Fail(path, "file is empty (expected a point cloud)");
  PointCloud cloud;
  const std::string ext = LowerExtension(path);
  const bool ply_magic = text.starts_with("ply\n") || text.starts_with("ply\r\n");
  const bool pcd_magic = text.starts_with("# .PCD") || text.starts_with("VERSION");
  if (ext == ".pcd" || (ext != ".ply" && !ply_magic && pcd_magic)) {
    ReadPcd(path, text, &cloud);
  } else if (ext == ".ply" || ply_magic) {
    ReadPly(path, text, &cloud);
  } else {
    ReadText(path, text, &cloud);
  }
  return cloud;
}

namespace {

// The whole of WritePcd but the rename: the file at `tmp`.
void WritePcdTo(const fs::path& tmp, std::span<const PcdPoint> points,
                const PcdViewpoint& viewpoint) {
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (file == nullptr) {
    throw std::runtime_error("cannot create PCD file " + tmp.string() + ": " +
                             std::strerror(errno));
  }
  auto fail = [&](const std::string& what) {
    const int err = errno;
    if (file != nullptr) std::fclose(file);
    throw std::runtime_error("cannot write PCD file " + tmp.string() + ": " + what + " (" +
                             std::strerror(err) + ")");
  };
  const std::string n = std::to_string(points.size());
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS x y z intensity ring t\n"
      "SIZE 4 4 4 4 2 8\n"
      "TYPE F F F F U F\n"
      "COUNT 1 1 1 1 1 1\n"
      "WIDTH " +
      n +
      "\n"
      "HEIGHT 1\n"
      "VIEWPOINT " +
      ShortestText(viewpoint.tx) + " " + ShortestText(viewpoint.ty) + " " +
      ShortestText(viewpoint.tz) + " " + ShortestText(viewpoint.qw) + " " +
      ShortestText(viewpoint.qx) + " " + ShortestText(viewpoint.qy) + " " +
      ShortestText(viewpoint.qz) +
      "\n"
      "POINTS " +
      n +
      "\n"
      "DATA binary\n";
  if (std::fwrite(header.data(), 1, header.size(), file) != header.size()) fail("header");
  constexpr size_t kStep = 26;
  constexpr size_t kChunk = 1 << 15;  // points per write
  std::vector<unsigned char> buffer(std::min(points.size(), kChunk) * kStep);
  for (size_t start = 0; start < points.size(); start += kChunk) {
    const size_t count = std::min(kChunk, points.size() - start);
    unsigned char* out = buffer.data();
    for (size_t i = 0; i < count; ++i, out += kStep) {
      const PcdPoint& p = points[start + i];
      PutLittle(out + 0, std::bit_cast<uint32_t>(p.x), 4);
      PutLittle(out + 4, std::bit_cast<uint32_t>(p.y), 4);
      PutLittle(out + 8, std::bit_cast<uint32_t>(p.z), 4);
      PutLittle(out + 12, std::bit_cast<uint32_t>(p.intensity), 4);
      PutLittle(out + 16, p.ring, 2);
      PutLittle(out + 18, std::bit_cast<uint64_t>(p.t), 8);
    }
    if (std::fwrite(buffer.data(), 1, count * kStep, file) != count * kStep) fail("data");
  }
  if (std::fflush(file) != 0) fail("flush");
  const int closed = std::fclose(file);
  file = nullptr;
  if (closed != 0) fail("close");
}

}  // namespace

void WritePcd(const std::filesystem::path& path, std::span<const PcdPoint> points,
              const PcdViewpoint& viewpoint) {
  WriteFileAtomically(path, [&](const fs::path& tmp) { WritePcdTo(tmp, points, viewpoint); });
}

}  // namespace rover::bench
