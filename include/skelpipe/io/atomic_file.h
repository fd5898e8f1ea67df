// Writing files so that a failed or interrupted run never leaves a partial one: bytes go to a
// temporary file in the destination's folder, which is renamed over the destination only when
// complete (rename is atomic within a file system).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "skelpipe/error.h"

namespace skelpipe::io {

// Temporary name used while writing `destination`: ".NAME.skelpipe-tmp-HOST-PID-N" in the same
// folder.
std::filesystem::path temporary_path_for(const std::filesystem::path& destination);
// ".skelpipe-tmp-HOST-PID-" (HOST: the host name, '-' and '/' made '_'): in the name of every
// temporary file this process makes (and of no other process's, on this host or another sharing
// the folder), for a cleanup that cannot wait for the writer (run's abort on a second SIGINT).
std::string temporary_marker();

// Writes `bytes` to `destination` atomically. On error nothing is left behind.
Status write_file_atomic(const std::filesystem::path& destination, std::span<const char> bytes);

// Several files that belong together (a .gltf, its .bin and images): one unit. All are written
// to temporary files first, then renamed in order, the last one (the .gltf) last. On error the
// temporaries are removed, and files already renamed into place are taken back: the previous
// versions are restored (kept under a second name, a hard link, until the last rename), or, where
// there was none or the file system has no hard links, the new files are removed. The renames
// run with SIGUSR1 blocked in the calling thread: `run`'s abort parks its workers with it, so a
// unit is never cut between its renames.
struct PendingFile {
  std::filesystem::path destination;
  std::span<const char> bytes;
};
Status write_files_atomic(std::span<const PendingFile> files);

}  // namespace skelpipe::io
