#include "io/file_bytes.h"

#include <cerrno>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace skelpipe::io {

Result<std::shared_ptr<FileBytes>> FileBytes::open(const std::filesystem::path& path, std::uint64_t size) {
  auto bytes = std::shared_ptr<FileBytes>(new FileBytes);
  if (size == 0) return bytes;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail("cannot open for reading");
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  if (map != MAP_FAILED) {
    ::close(fd);
    bytes->mapped_ = true;
    bytes->data_ = static_cast<const unsigned char*>(map);
    bytes->size_ = size;
    return bytes;
  }
  bytes->heap_.reset(new unsigned char[size]);  // default-initialised: not zeroed
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n =
        ::pread(fd, bytes->heap_.get() + done, size - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (done != size) return fail("read error");
  bytes->data_ = bytes->heap_.get();
  bytes->size_ = size;
  return bytes;
}

FileBytes::~FileBytes() {
  if (mapped_) ::munmap(const_cast<unsigned char*>(data_), size_);
}

Result<std::shared_ptr<FileBytes>> read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return fail("no such file");
  if (std::filesystem::is_directory(status)) return fail("is a directory, not a glTF file");
  std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return fail("cannot read: ", ec.message());
  if (size > kMaxFileBytes) return fail("file is ", size, " bytes; the limit is ", kMaxFileBytes);
  return FileBytes::open(path, size);
}

}  // namespace skelpipe::io
