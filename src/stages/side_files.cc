// Side files of a stage (stages/side_files.h).
#include "skelpipe/stages/side_files.h"

#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"

namespace skelpipe {

Status check_side_file_template(std::string_view tpl, std::span<const std::string_view> extra_keys) {
  std::vector<std::string_view> keys(extra_keys.begin(), extra_keys.end());
  keys.push_back(kOutputDirKey);
  if (Status s = check_file_template(tpl, keys); !s) return s;
  if (has_placeholder(tpl, kOutputDirKey) && !tpl.starts_with("{output_dir}"))
    return fail("\"", tpl, "\": {output_dir} must begin the template (\"{output_dir}/{stem}.html\")");
  return Status::ok();
}

SideFiles::SideFiles(std::filesystem::path input, std::filesystem::path input_base, std::filesystem::path base_dir,
                     std::vector<NamedFile> reads, std::vector<NamedFile> writes, std::filesystem::path output)
    : input_(std::move(input)),
      abs_input_(std::filesystem::absolute(input_)),
      abs_base_(input_base.empty() ? abs_input_.parent_path() : std::filesystem::absolute(input_base)),
      base_dir_(std::move(base_dir)),
      output_(std::move(output)),
      reads_(std::move(reads)),
      writes_(std::move(writes)) {}

SideFiles SideFiles::from_job(const Job& job, const RunContext& ctx) {
  std::vector<NamedFile> reads, writes;
  if (job.asset) {
    reads = io::asset_files(*job.asset);
    if (!job.output.empty()) writes = io::output_files(*job.asset, job.output);
  }
  return SideFiles(job.input, job.input_base, ctx.config_dir, std::move(reads), std::move(writes), job.output);
}

Result<std::filesystem::path> SideFiles::plan(std::string_view tpl, std::span<const TemplateValue> extra,
                                              std::string role) {
  std::vector<TemplateValue> values(extra.begin(), extra.end());
  const bool at_output = has_placeholder(tpl, kOutputDirKey);
  if (at_output) {
    if (output_.empty()) return fail("\"", tpl, "\": {output_dir}: this run writes no glTF output");
    const std::filesystem::path dir = output_.parent_path();
    values.push_back({kOutputDirKey, dir.empty() ? std::string(".") : dir.string()});
  }
  auto path = fill_file_template(tpl, abs_input_, abs_base_, values);
  if (!path) return path.error();
  // The output's path is the run's (relative to the working folder), not the pipeline file's.
  const std::filesystem::path file =
      (path->is_relative() && !at_output ? base_dir_ / *path : *path).lexically_normal();
  planned_.push_back({file, std::move(role)});
  return file;
}

std::filesystem::path SideFiles::plan_beside(const std::filesystem::path& planned, std::string_view name,
                                             std::string role) {
  const std::filesystem::path file = planned.parent_path() / name;
  planned_.push_back({file, std::move(role)});
  return file;
}

Status SideFiles::check(WriteClaims* claims) const {
  std::vector<NamedFile> writes = writes_;
  writes.insert(writes.end(), planned_.begin(), planned_.end());
  if (auto clash = find_write_clash(reads_, writes)) return fail(*clash);
  return claims ? claims->claim(input_, planned_) : Status::ok();
}

void SideFiles::add(std::filesystem::path path, std::string bytes) { pending_.push_back({std::move(path), std::move(bytes)}); }

Status SideFiles::write(StageReport& report) const {
  std::vector<io::PendingFile> files;
  for (const Pending& p : pending_) {
    std::error_code ec;
    std::filesystem::create_directories(p.path.parent_path(), ec);
    if (ec) return fail(p.path.string(), ": cannot make its folder: ", ec.message());
    files.push_back({p.path, std::span<const char>(p.bytes.data(), p.bytes.size())});
  }
  if (Status s = io::write_files_atomic(files); !s) return s;
  for (const Pending& p : pending_) report.files.push_back(p.path);
  return Status::ok();
}

}  // namespace skelpipe
