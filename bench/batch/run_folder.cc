#include "bench/batch/run_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>

#include "sim/core/input_error.h"

namespace usvs::bench {
namespace fs = std::filesystem;

DirectoryLock::DirectoryLock(const fs::path& directory) {
  const std::string path = (directory / ".lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path, "lock", "", "a writable output directory");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw InputError(directory.string(), "--out", "", "a directory no other usvs bench is writing to (it is locked)");
  }
}

DirectoryLock::~DirectoryLock() { ::close(fd_); }

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw InputError(temporary, "output", "", "a writable file");
  }
  fs::rename(temporary, path);
}

}  // namespace usvs::bench
