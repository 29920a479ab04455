// Writes a file atomically: bytes go to a temporary file beside the target, which is renamed
// over the target only by Commit(). Destroyed without Commit (an error, an exception), it removes
// the temporary, so a failed write never leaves a partial file under the final name.
#pragma once

#include <cstdio>
#include <string>

#include "prts/status.h"

namespace prt {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  Status Open();
  FILE* file() { return file_; }
  Status Write(const void* data, size_t size);
  // Flushes, syncs and renames over the target.
  Status Commit();

 private:
  std::string path_, temp_;
  FILE* file_ = nullptr;
  bool committed_ = false;
};

// Writes `bytes` to `path` atomically.
Status WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace prt
