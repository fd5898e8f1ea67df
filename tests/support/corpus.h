// The shared third-party corpus (../shared/corpus, see its MANIFEST.md) and its manifest.json,
// for the tests that read it. The folder comes from the SKELPIPE_CORPUS_DIR compile definition.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace skelpipe::testing {

inline const std::filesystem::path& corpus_dir() {
  static const std::filesystem::path dir = SKELPIPE_CORPUS_DIR;
  return dir;
}

// manifest.json, parsed once; an empty object (and a test failure) when it cannot be read.
inline const nlohmann::json& corpus_manifest() {
  static const nlohmann::json m = [] {
    std::ifstream in(corpus_dir() / "manifest.json");
    if (!in) {
      ADD_FAILURE() << "cannot open " << (corpus_dir() / "manifest.json");
      return nlohmann::json::object();
    }
    return nlohmann::json::parse(in);
  }();
  return m;
}

// The main file of `asset` as the manifest names it.
inline std::filesystem::path corpus_main_file(const std::string& asset) {
  for (const nlohmann::json& a : corpus_manifest()["assets"])
    if (a["name"] == asset) return corpus_dir() / asset / a["main_file"].get<std::string>();
  ADD_FAILURE() << "asset " << asset << " is not in manifest.json";
  return {};
}

// Every asset's main file, in manifest order.
inline std::vector<std::filesystem::path> corpus_main_files() {
  std::vector<std::filesystem::path> files;
  for (const nlohmann::json& a : corpus_manifest()["assets"])
    files.push_back(corpus_main_file(a["name"].get<std::string>()));
  return files;
}

}  // namespace skelpipe::testing
