// Findings: what `validate` says about an asset. Plain data, shared by the structural checks of
// io/ (io/gltf_checks.h) and the animation-quality checks of stages/validate.h.
//
// Every check has a stable UPPER_SNAKE code, a default severity and a one-line summary, all in
// one catalogue (checks()). Where the Khronos glTF-Validator has a check of the same meaning, the
// code is the validator's own (ACCESSOR_WEIGHTS_NON_NORMALIZED, NODE_LOOP, ...), so a finding can
// be looked up in either tool's documentation.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace skelpipe {

enum class Severity { info, warning, error };
std::string_view to_string(Severity severity);  // "info", "warning", "error"

// The group a check belongs to; `skelpipe validate --list-checks` prints them by group.
enum class CheckGroup { file, schema, extension, structure, skin, animation, quality, policy };
std::string_view to_string(CheckGroup group);

struct CheckInfo {
  std::string_view code;
  Severity severity;
  CheckGroup group;
  std::string_view summary;  // one line: what the check finds
};

// Every check skelpipe knows, in a fixed order (groups in enum order).
std::span<const CheckInfo> checks();
const CheckInfo* find_check(std::string_view code);

struct Finding {
  std::string code;        // a code of checks()
  Severity severity = Severity::error;
  std::string path;        // glTF path: "animations[2].channels[7]", "nodes[4]"; empty: the file
  std::string message;     // names the node (by name), key index and time where there are some
  bool operator==(const Finding&) const = default;
};

// Collects findings. The severity comes from the catalogue; `limit_per_code` caps how many
// findings of one code are kept (the rest are counted, so a 10,000-vertex mesh with bad weights
// gives a readable report and the summary still says how many there were).
class Findings {
 public:
  explicit Findings(std::size_t limit_per_code = 20) : limit_per_code_(limit_per_code) {}

  // `code` must be in the catalogue (a typo is a bug: asserted in debug builds).
  void add(std::string_view code, std::string path, std::string message);

  const std::vector<Finding>& all() const { return findings_; }
  // Findings of `code` that were not kept because of the cap.
  std::size_t suppressed(std::string_view code) const;
  std::size_t suppressed_total() const;
  // Findings (kept or not) of `code`, and of `severity` by catalogue severity.
  std::size_t count(std::string_view code) const;
  bool has_errors() const;
  bool empty() const { return findings_.empty(); }

 private:
  struct Tally {
    std::string code;
    std::size_t total = 0;
  };
  std::size_t limit_per_code_;
  std::vector<Finding> findings_;
  std::vector<Tally> tallies_;
};

}  // namespace skelpipe
