// The reports of `validate`: text for people, JSON for programs, JUnit XML for CI servers.
// Names inside a bad file may be anything: every report stays valid UTF-8 (invalid bytes become
// U+FFFD) and control characters never reach a terminal or an XML parser.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "skelpipe/stages/validate.h"
#include "skelpipe/util/counted.h"
#include "skelpipe/util/text.h"

namespace skelpipe {
namespace {

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

// One line per finding, as compilers print diagnostics, so editors and CI log parsers link them:
//   walk.glb: error: animations[0].samplers[3].input: key 5 ... [ACCESSOR_ANIMATION_INPUT_NON_INCREASING]
std::string finding_line(const std::filesystem::path& file, const Finding& f) {
  return clean_text(file.string()) + ": " + finding_text(f);
}

struct Totals {
  std::size_t errors = 0, warnings = 0, infos = 0, failed = 0;
  double seconds = 0;
};

Totals totals(std::span<const FileValidation> files, Severity fail_on) {
  Totals t;
  for (const FileValidation& f : files) {
    t.errors += f.count(Severity::error);
    t.warnings += f.count(Severity::warning);
    t.infos += f.count(Severity::info);
    t.failed += f.passed(fail_on) ? 0 : 1;
    t.seconds += f.seconds;
  }
  return t;
}

std::string counts_text(std::size_t errors, std::size_t warnings, std::size_t infos) {
  return counted(errors, "error") + ", " + counted(warnings, "warning") + ", " + counted(infos, "info");
}

}  // namespace

std::string finding_text(const Finding& f) {
  return std::string(to_string(f.severity)) + ": " + (f.path.empty() ? "" : clean_text(f.path) + ": ") +
         clean_text(f.message) + " [" + f.code + "]";
}

std::string format_text(std::span<const FileValidation> files, Severity fail_on, bool list_infos) {
  std::string out;
  for (const FileValidation& f : files) {
    for (const Finding& finding : f.findings)
      if (list_infos || finding.severity != Severity::info) out += finding_line(f.file, finding) + "\n";
    // Infos over the cap are not announced when infos are not listed at all.
    const std::size_t unlisted =
        f.suppressed_total() - (list_infos ? 0 : f.suppressed[static_cast<int>(Severity::info)]);
    if (unlisted)
      out += clean_text(f.file.string()) + ": note: " + std::to_string(unlisted) +
             " more findings of the same codes not shown\n";
    out += clean_text(f.file.string()) + ": " + (f.passed(fail_on) ? "passed" : "FAILED") + " (" +
           counts_text(f.count(Severity::error), f.count(Severity::warning),
                       f.count(Severity::info)) + ")\n";
  }
  const Totals t = totals(files, fail_on);
  out += std::to_string(files.size()) + (files.size() == 1 ? " file" : " files") + ", " +
         std::to_string(t.failed) + " failed: " + counts_text(t.errors, t.warnings, t.infos) +
         (!list_infos && t.infos ? " (infos not listed)" : "") + "\n";
  return out;
}

std::string format_json(std::span<const FileValidation> files, Severity fail_on) {
  using nlohmann::json;
  const Totals t = totals(files, fail_on);
  json report = {{"tool", "skelpipe validate"},
                 {"fail_on", std::string(to_string(fail_on))},
                 {"summary",
                  {{"files", files.size()},
                   {"failed", t.failed},
                   {"errors", t.errors},
                   {"warnings", t.warnings},
                   {"infos", t.infos}}},
                 {"files", json::array()}};
  for (const FileValidation& f : files) {
    json findings = json::array();
    for (const Finding& finding : f.findings)
      findings.push_back({{"code", finding.code},
                          {"severity", std::string(to_string(finding.severity))},
                          {"path", finding.path},
                          {"message", finding.message}});
    report["files"].push_back({{"file", f.file.string()},
                               {"status", f.passed(fail_on) ? "passed" : "failed"},
                               {"seconds", f.seconds},
                               {"errors", f.count(Severity::error)},
                               {"warnings", f.count(Severity::warning)},
                               {"infos", f.count(Severity::info)},
                               {"suppressed", f.suppressed_total()},
                               {"findings", std::move(findings)}});
  }
  return report.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

// JUnit XML as Jenkins, GitLab, GitHub Actions reporters and Azure read it: one testcase per file;
// a file that fails has one <failure> (message: the counts and the first finding; body: every
// finding at or above fail_on, one per line); findings below fail_on go to <system-out>.
std::string format_junit(std::span<const FileValidation> files, Severity fail_on) {
  const Totals t = totals(files, fail_on);
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  const std::string counts = "tests=\"" + std::to_string(files.size()) + "\" failures=\"" +
                             std::to_string(t.failed) + "\" errors=\"0\" skipped=\"0\" time=\"" +
                             seconds_text(t.seconds) + "\"";
  out += "<testsuites name=\"skelpipe validate\" " + counts + ">\n";
  out += "  <testsuite name=\"skelpipe validate\" " + counts + ">\n";
  for (const FileValidation& f : files) {
    out += "    <testcase classname=\"skelpipe.validate\" name=\"" + xml_escape(f.file.string()) +
           "\" file=\"" + xml_escape(f.file.string()) + "\" time=\"" + seconds_text(f.seconds) + "\"";
    std::string failing, other;
    const Finding* first = nullptr;
    for (const Finding& finding : f.findings) {
      const std::string line = xml_escape(finding_line(f.file, finding)) + "\n";
      if (finding.severity >= fail_on) {
        failing += line;
        if (!first) first = &finding;
      } else {
        other += line;
      }
    }
    if (!first && other.empty()) {
      out += "/>\n";
      continue;
    }
    out += ">\n";
    if (first)
      out += "      <failure type=\"" + first->code + "\" message=\"" +
             xml_escape(counts_text(f.count(Severity::error), f.count(Severity::warning),
                                    f.count(Severity::info)) +
                        "; first: " + first->code + (first->path.empty() ? "" : " at " + first->path) +
                        ": " + first->message) +
             "\">" + failing + "</failure>\n";
    if (!other.empty()) out += "      <system-out>" + other + "</system-out>\n";
    out += "    </testcase>\n";
  }
  out += "  </testsuite>\n</testsuites>\n";
  return out;
}

}  // namespace skelpipe
