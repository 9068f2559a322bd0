// SPDX-License-Identifier: Apache-2.0
#include "io/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "util/check.h"

namespace rarm::io {

struct MappedFile::Impl {
  std::string path;
  const uint8_t* data = nullptr;
  size_t size = 0;
  bool mapped = false;          // data is an mmap of `size` bytes, unmapped by the destructor
  std::vector<uint8_t> buffer;  // owns the bytes when they were read instead of mapped

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (mapped) munmap(const_cast<uint8_t*>(data), size);
  }
};

namespace {

[[noreturn]] void io_error(const std::string& path, const char* what, int err) {
  fail(ErrorCode::kIo, path, ": ", what, " (", std::strerror(err), ")");
}

// Closes the descriptor on every path out of `open`; the mapping (if any) outlives it.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() { ::close(fd_); }
  int get() const { return fd_; }

 private:
  int fd_;
};

void read_all(int fd, const std::string& path, std::vector<uint8_t>& buffer) {
  size_t done = 0;
  while (done < buffer.size()) {
    const ssize_t n = ::read(fd, buffer.data() + done, buffer.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      io_error(path, "cannot read", errno);
    }
    if (n == 0) {
      fail(ErrorCode::kIo, path, ": file ended after ", done, " of ", buffer.size(),
           " bytes (was it truncated while being read?)");
    }
    done += static_cast<size_t>(n);
  }
}

}  // namespace

MappedFile MappedFile::open(const std::string& path, MapMode mode) {
  int fd;
  do {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) io_error(path, "cannot open", errno);
  const FileDescriptor file(fd);

  struct stat info {};
  if (::fstat(file.get(), &info) != 0) io_error(path, "cannot stat", errno);
  // Directories, pipes and devices have no meaningful size to map or read.
  if (!S_ISREG(info.st_mode)) fail(ErrorCode::kIo, path, ": not a regular file");
  if (static_cast<uintmax_t>(info.st_size) > std::numeric_limits<size_t>::max()) {
    fail(ErrorCode::kIo, path, ": file of ", info.st_size, " bytes does not fit in memory");
  }

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->size = static_cast<size_t>(info.st_size);
  // mmap rejects length 0, and an empty file has no bytes to read: data stays nullptr.
  if (impl->size == 0) return MappedFile(std::move(impl));

  if (mode != MapMode::kRead) {
    void* addr = ::mmap(nullptr, impl->size, PROT_READ, MAP_PRIVATE, file.get(), 0);
    if (addr != MAP_FAILED) {
      impl->data = static_cast<const uint8_t*>(addr);
      impl->mapped = true;
      return MappedFile(std::move(impl));
    }
    if (mode == MapMode::kMap) io_error(path, "cannot map", errno);
  }

  impl->buffer.resize(impl->size);
  read_all(file.get(), path, impl->buffer);
  impl->data = impl->buffer.data();
  return MappedFile(std::move(impl));
}

MappedFile::MappedFile(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MappedFile::MappedFile(MappedFile&&) noexcept = default;
MappedFile& MappedFile::operator=(MappedFile&&) noexcept = default;
MappedFile::~MappedFile() = default;

const uint8_t* MappedFile::data() const noexcept { return impl_->data; }
size_t MappedFile::size() const noexcept { return impl_->size; }
const std::string& MappedFile::path() const noexcept { return impl_->path; }
bool MappedFile::is_mapped() const noexcept { return impl_->mapped; }

}  // namespace rarm::io
