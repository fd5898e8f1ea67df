// A file's bytes, as every glTF reader of io/ reads them (the reader, asset_files). Private to io/.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>

#include "skelpipe/error.h"

namespace skelpipe::io {

// tinygltf takes the size as unsigned int; larger files are refused up front.
constexpr std::uint64_t kMaxFileBytes = std::uint64_t{2} << 30;

// The input file's bytes, mapped read-only and populated up front (MAP_POPULATE: one call maps
// every page, none faults in later). The mapping shares the page cache, so reading touches no
// fresh memory: on this project's VMs fresh memory is the cost of a run (a 4 KiB page fault costs
// ~12 us, and memory the host has reclaimed costs ~1.5 ms/MB even on huge pages), and the 20 MB
// stress clip used to be read into 20 MB of new memory, then copied by tinygltf into 20 MB more.
// Now the GLB BIN chunk is decoded straight from the mapping (SourceDocument::buffers), which
// lives as long as the document. Where a file cannot be mapped (a pipe, a special file system),
// its bytes are read into memory instead. As with any mapped input (compilers map their sources),
// a file truncated by another process while skelpipe reads it would end the run with SIGBUS.
class FileBytes {
 public:
  static Result<std::shared_ptr<FileBytes>> open(const std::filesystem::path& path, std::uint64_t size);
  ~FileBytes();
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  const unsigned char* data() const { return data_; }
  std::size_t size() const { return size_; }
  std::span<const unsigned char> bytes() const { return {data_, size_}; }

 private:
  FileBytes() = default;
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
  std::unique_ptr<unsigned char[]> heap_;  // when the file could not be mapped
};

// The bytes of the regular file at `path`. Errors (no file name): no such file, a directory,
// unreadable, larger than kMaxFileBytes.
Result<std::shared_ptr<FileBytes>> read_file_bytes(const std::filesystem::path& path);

}  // namespace skelpipe::io
