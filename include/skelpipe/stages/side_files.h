// Files a stage writes beside the job's glTF output (twists' export, pose_mesh's meshes, report's
// pages), planned, checked and written the same way by every stage:
//   1. plan() each file: its template filled (util/file_template.h) for the job's input, a
//      relative path against the pipeline's folder;
//   2. check() them all: refused when one would replace a file of the input, the job's output
//      files or another planned file; then claimed in the run (RunContext::claims), so no two
//      inputs of a batch write one;
//   3. add() their bytes as they are made, and write() them at the end as one unit: folders made,
//      every file atomic, none left behind when one fails (io/atomic_file.h).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/stages/stage.h"
#include "skelpipe/util/file_identity.h"
#include "skelpipe/util/file_template.h"

namespace skelpipe {

// Besides the input's placeholders and the stage's own, a side file's template takes
// {output_dir}: the folder of the job's glTF output as the run names it (after --output), so that
// "{output_dir}/{stem}.html" follows the output wherever a run sends it. It must begin the
// template; a job that writes no glTF has none (an error naming the template).
inline constexpr std::string_view kOutputDirKey = "output_dir";
Status check_side_file_template(std::string_view tpl, std::span<const std::string_view> extra_keys = {});

class SideFiles {
 public:
  // The files of `input` (its asset's own files are `reads`; `writes` are the files of the job's
  // glTF `output`, empty when it writes none), relative templates resolving against `base_dir`
  // (those starting {output_dir}: as the output's path does); {dir} is relative to `input_base`
  // (the input's own folder when empty). For a job of a run, from_job() fills these.
  SideFiles(std::filesystem::path input, std::filesystem::path input_base, std::filesystem::path base_dir,
            std::vector<NamedFile> reads, std::vector<NamedFile> writes, std::filesystem::path output = {});
  static SideFiles from_job(const Job& job, const RunContext& ctx);

  // The path of `tpl` filled with the input's placeholders and `extra`; `role` names the file in
  // messages ("twists export of animations[0] skins[0]").
  Result<std::filesystem::path> plan(std::string_view tpl, std::span<const TemplateValue> extra, std::string role);
  // A file named `name` in the folder of `planned` (a path plan() returned, already resolved).
  std::filesystem::path plan_beside(const std::filesystem::path& planned, std::string_view name, std::string role);
  const std::vector<NamedFile>& planned() const { return planned_; }

  // Refuses a planned file that would replace a file the input reads, one of the job's outputs or
  // another planned file; then claims them all for the input in the run (`claims` null: outside
  // a run, nothing to claim).
  Status check(WriteClaims* claims) const;

  void add(std::filesystem::path path, std::string bytes);
  // Writes every added file, atomically as one unit, after making their folders, and lists them
  // in `report.files` (`run` prints them under the file's line; `run --report` keeps them).
  Status write(StageReport& report) const;

 private:
  std::filesystem::path input_, abs_input_, abs_base_, base_dir_, output_;
  std::vector<NamedFile> reads_, writes_, planned_;
  struct Pending {
    std::filesystem::path path;
    std::string bytes;
  };
  std::vector<Pending> pending_;
};

}  // namespace skelpipe
