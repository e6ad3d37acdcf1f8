// An input held as a GDAL in-memory file (/vsimem/), for the raster readers, which read
// through GDAL and take GDAL paths: no disk I/O per input.
#ifndef ROVER_FUZZ_MEMORY_FILE_H_
#define ROVER_FUZZ_MEMORY_FILE_H_

#include <cpl_vsi.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace rover::fuzz {

class MemoryFile {
 public:
  // `name` (with its extension) under /vsimem/; the bytes are not copied and must outlive it.
  MemoryFile(const std::string& name, const uint8_t* data, size_t size)
      : path_("/vsimem/" + name) {
    VSIFCloseL(VSIFileFromMemBuffer(path_.c_str(), const_cast<GByte*>(data),
                                    static_cast<vsi_l_offset>(size), /*bTakeOwnership=*/FALSE));
  }
  ~MemoryFile() { VSIUnlink(path_.c_str()); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace rover::fuzz

#endif  // ROVER_FUZZ_MEMORY_FILE_H_
