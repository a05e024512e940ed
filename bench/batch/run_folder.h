// A batch run's output folder: an exclusive lock for the run's lifetime, and files replaced
// whole (written beside, then renamed over), so that a reader or a killed run never sees half a
// summary.
#pragma once

#include <filesystem>
#include <string>

namespace usvs::bench {

// An exclusive lock on DIR/.lock for the lifetime of a run: two processes appending to one
// results.csv (a requeued cluster task while the old one still runs) would duplicate trials.
// Throws InputError naming the directory when another run holds it.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::filesystem::path& directory);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Writes `text` to path.tmp and renames it over `path`.
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace usvs::bench
