#include "skelpipe/io/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

namespace skelpipe::io {

std::string temporary_marker() {
  // The host as well as the process: shards on several machines (or containers, where every
  // process may be PID 1) share an output folder, and an abort removes only its own temporaries.
  static const std::string marker = [] {
    char host[65] = {};
    if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::strcpy(host, "host");
    for (char* c = host; *c; ++c)
      if (*c == '/' || *c == '-') *c = '_';
    return ".skelpipe-tmp-" + std::string(host) + "-" + std::to_string(::getpid()) + "-";
  }();
  return marker;
}

std::filesystem::path temporary_path_for(const std::filesystem::path& destination) {
  static std::atomic<unsigned> counter{0};
  std::string name = "." + destination.filename().string() + temporary_marker() + std::to_string(counter++);
  return destination.parent_path() / name;
}

Status write_files_atomic(std::span<const PendingFile> files) {
  std::vector<std::filesystem::path> temporaries;
  auto discard = [&temporaries] {
    std::error_code ignored;
    for (const auto& t : temporaries) std::filesystem::remove(t, ignored);
  };
  for (const PendingFile& f : files) {
    std::filesystem::path tmp = temporary_path_for(f.destination);
    temporaries.push_back(tmp);
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      int err = errno;
      discard();
      return fail(f.destination.string(), ": cannot create: ", std::strerror(err));
    }
    out.write(f.bytes.data(), static_cast<std::streamsize>(f.bytes.size()));
    out.close();
    if (!out) {
      discard();
      return fail(f.destination.string(), ": write failed (disk full?)");
    }
  }
  // Before a file that others depend on is replaced, its previous version gets a second name (a
  // hard link: the destination never goes missing), so that a failed rename further on can put
  // it back: the previous output stays whole, the new one never appears in part.
  std::vector<std::filesystem::path> backups(files.size());
  // The renames are one step for `run`'s abort (a second SIGINT parks every worker with SIGUSR1,
  // then removes this process's temporaries, backups included): a worker is parked before the
  // unit's first rename or after its last, never between, where the new .bin would stand beside
  // the old .gltf.
  sigset_t park, before;
  sigemptyset(&park);
  sigaddset(&park, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &park, &before);
  struct Restore {
    const sigset_t& mask;
    ~Restore() { pthread_sigmask(SIG_SETMASK, &mask, nullptr); }
  } restore{before};
  auto drop_backups = [&backups] {
    std::error_code ignored;
    for (const auto& b : backups)
      if (!b.empty()) std::filesystem::remove(b, ignored);
  };
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::error_code ec;
    if (i + 1 < files.size() && std::filesystem::exists(files[i].destination, ec)) {
      std::filesystem::path backup = temporary_path_for(files[i].destination);
      std::filesystem::create_hard_link(files[i].destination, backup, ec);
      if (!ec) backups[i] = backup;  // else (no hard links there) the old version cannot come back
    }
    std::filesystem::rename(temporaries[i], files[i].destination, ec);
    if (ec) {
      std::error_code ignored;
      for (std::size_t k = 0; k < i; ++k) {
        if (backups[k].empty()) {
          std::filesystem::remove(files[k].destination, ignored);
        } else {
          std::filesystem::rename(backups[k], files[k].destination, ignored);
          backups[k].clear();
        }
      }
      drop_backups();
      discard();
      return fail(files[i].destination.string(), ": cannot rename the temporary file into place: ",
                  ec.message());
    }
  }
  drop_backups();
  return Status::ok();
}

Status write_file_atomic(const std::filesystem::path& destination, std::span<const char> bytes) {
  PendingFile file{destination, bytes};
  return write_files_atomic(std::span<const PendingFile>(&file, 1));
}

}  // namespace skelpipe::io
