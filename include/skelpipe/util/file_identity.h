// File identity: whether two paths name the same file, and the one check that no file a run
// writes replaces a file it reads or another of its writes. Every "is this output my input?"
// question asks here.
#pragma once

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace skelpipe {

// A key naming the file at `path`: its device and inode when the file exists (so `..`, symlinks
// and hard links name the same file as the plain path), else its normalised absolute path with
// every symlink of the existing part of the path resolved (so a file not yet written through a
// symlinked folder is still the same file as through the real one). Equal keys: the same file.
std::string file_identity(const std::filesystem::path& path);
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

// A file and what it is to the run, for messages: "simpleMorphAnimation.bin" and
// "buffers[0] of input SimpleMorph.gltf".
struct NamedFile {
  std::filesystem::path path;
  std::string role;
};

// The first write (in order) that would replace a file in `reads` or a file an earlier write
// already claims: "OUT.bin (the .bin of output OUT.gltf) would replace in.bin (buffers[0] of
// input IN.gltf)"; nullopt when there is none. Writes and reads are compared by file_identity().
std::optional<std::string> find_write_clash(std::span<const NamedFile> reads,
                                            std::span<const NamedFile> writes);

}  // namespace skelpipe
