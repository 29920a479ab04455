// Writes a file atomically: bytes go to a temporary file beside the target, which is renamed
// over the target only by Commit(). Destroyed without Commit (an error, an exception), it removes
// the temporary, so a failed write never leaves a partial file under the final name; an interrupt
// (SIGINT, SIGTERM, SIGHUP) removes it too. The FILE* is seekable (opened "w+b").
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
  int slot_ = -1;  // in the interrupt handler's list of temporaries
};

// Writes `bytes` to `path` atomically.
Status WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace prt
