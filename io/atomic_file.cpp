#include "io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace prt {

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temp_(path_ + ".tmp" + std::to_string(getpid())) {}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) std::remove(temp_.c_str());
}

Status AtomicFile::Open() {
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_) return IoError(path_ + ": cannot create (" + std::strerror(errno) + ")");
  return Status::Ok();
}

Status AtomicFile::Write(const void* data, size_t size) {
  if (size && std::fwrite(data, 1, size, file_) != size)
    return IoError(path_ + ": write failed (" + std::strerror(errno) + ")");
  return Status::Ok();
}

Status AtomicFile::Commit() {
  if (std::fflush(file_) != 0 || fsync(fileno(file_)) != 0)
    return IoError(path_ + ": flush failed (" + std::strerror(errno) + ")");
  const int closed = std::fclose(file_);
  file_ = nullptr;
  if (closed != 0) return IoError(path_ + ": close failed (" + std::strerror(errno) + ")");
  if (std::rename(temp_.c_str(), path_.c_str()) != 0)
    return IoError(path_ + ": rename failed (" + std::strerror(errno) + ")");
  committed_ = true;
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicFile out(path);
  PRT_RETURN_IF_ERROR(out.Open());
  PRT_RETURN_IF_ERROR(out.Write(bytes.data(), bytes.size()));
  return out.Commit();
}

}  // namespace prt
