// Files a run's stages write besides the outputs the runner plans (a `twists` export): each job
// claims its files here before writing any, so that two inputs of one batch, in any order and
// with any -j, never write one file, and no such file replaces a file the run reads, one of its
// outputs or its report. One WriteClaims per run, shared by all its jobs (thread-safe).
#pragma once

#include <filesystem>
#include <map>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/util/file_identity.h"

namespace skelpipe {

class WriteClaims {
 public:
  // `reserved`: files nobody may claim (the run's inputs and the files they refer to, its
  // outputs, its --report file), each with its role for messages.
  explicit WriteClaims(std::span<const NamedFile> reserved = {});

  // Claims every file of `files` for the job of `input`, all or none: refused when one of them is
  // reserved, or claimed by another input ("OUT (ROLE of input B) is also written by input A
  // (ROLE)"). A job may claim its own files again.
  Status claim(const std::filesystem::path& input, std::span<const NamedFile> files);

 private:
  struct Owner {
    std::string input;  // empty: reserved
    NamedFile file;
  };
  std::mutex mutex_;
  std::map<std::string, Owner> owners_;  // file_identity -> owner
};

}  // namespace skelpipe
