#include "io/atomic_file.h"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>

namespace prt {
namespace {

// Temporaries to unlink if the process is interrupted (SIGINT, SIGTERM, SIGHUP), so that an
// interrupted bake leaves nothing behind. SIGKILL cannot be caught: then a temporary may remain,
// but never a partial file under the final name. Fixed-size storage: the handler may only call
// async-signal-safe functions, and reads these slots without locking.
constexpr int kSlots = 8;
char g_temp_paths[kSlots][4096];
volatile sig_atomic_t g_slot_used[kSlots];
std::mutex g_slots_mutex;

extern "C" void RemoveTemporariesAndDie(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (g_slot_used[i]) unlink(g_temp_paths[i]);
  signal(sig, SIG_DFL);
  raise(sig);
}

int Register(const std::string& temp) {
  std::lock_guard lock(g_slots_mutex);
  static bool installed = [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction action {};
      action.sa_handler = RemoveTemporariesAndDie;
      sigemptyset(&action.sa_mask);
      sigaction(sig, &action, nullptr);
    }
    return true;
  }();
  (void)installed;
  if (temp.size() >= sizeof g_temp_paths[0]) return -1;
  for (int i = 0; i < kSlots; ++i)
    if (!g_slot_used[i]) {
      std::memcpy(g_temp_paths[i], temp.c_str(), temp.size() + 1);
      g_slot_used[i] = 1;
      return i;
    }
  return -1;
}

void Unregister(int slot) {
  if (slot < 0) return;
  std::lock_guard lock(g_slots_mutex);
  g_slot_used[slot] = 0;
}

}  // namespace

namespace {

// The permissions a file created by open(2) would get: 0666 less the umask, read once (umask can
// only be read by setting it).
mode_t CreatedFileMode() {
  static const mode_t mode = [] {
    const mode_t mask = umask(0);
    umask(mask);
    return mode_t(0666 & ~mask);
  }();
  return mode;
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_ && !temp_.empty()) std::remove(temp_.c_str());
  Unregister(slot_);
}

Status AtomicFile::Open() {
  // mkstemp creates a new file under an unpredictable name (O_CREAT | O_EXCL): a planted file or
  // link at that name cannot redirect the write, and two writers of one output never share a
  // temporary. The rename in Commit replaces whatever is at the final name (a link included)
  // without following it.
  std::string name = path_ + ".tmpXXXXXX";
  const int fd = mkstemp(name.data());
  if (fd < 0) return IoError(path_ + ": cannot create (" + std::strerror(errno) + ")");
  temp_ = name;
  slot_ = Register(temp_);
  if (fchmod(fd, CreatedFileMode()) != 0 || !(file_ = fdopen(fd, "w+b"))) {
    const int error = errno;
    close(fd);
    return IoError(path_ + ": cannot create (" + std::strerror(error) + ")");
  }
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
  Unregister(slot_);
  slot_ = -1;
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicFile out(path);
  PRT_RETURN_IF_ERROR(out.Open());
  PRT_RETURN_IF_ERROR(out.Write(bytes.data(), bytes.size()));
  return out.Commit();
}

}  // namespace prt
