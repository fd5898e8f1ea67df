// Side files of a stage (stages/side_files.h).
#include "skelpipe/stages/side_files.h"

#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"

namespace skelpipe {

SideFiles::SideFiles(std::filesystem::path input, std::filesystem::path input_base, std::filesystem::path base_dir,
                     std::vector<NamedFile> reads, std::vector<NamedFile> writes)
    : input_(std::move(input)),
      abs_input_(std::filesystem::absolute(input_)),
      abs_base_(input_base.empty() ? abs_input_.parent_path() : std::filesystem::absolute(input_base)),
      base_dir_(std::move(base_dir)),
      reads_(std::move(reads)),
      writes_(std::move(writes)) {}

SideFiles SideFiles::from_job(const Job& job, const RunContext& ctx) {
  std::vector<NamedFile> reads, writes;
  if (job.asset) {
    reads = io::asset_files(*job.asset);
    if (!job.output.empty()) writes = io::output_files(*job.asset, job.output);
  }
  return SideFiles(job.input, job.input_base, ctx.config_dir, std::move(reads), std::move(writes));
}

Result<std::filesystem::path> SideFiles::plan(std::string_view tpl, std::span<const TemplateValue> extra,
                                              std::string role) {
  auto path = fill_file_template(tpl, abs_input_, abs_base_, extra);
  if (!path) return path.error();
  return plan_path(*path, std::move(role));
}

std::filesystem::path SideFiles::plan_path(const std::filesystem::path& path, std::string role) {
  const std::filesystem::path file = (path.is_relative() ? base_dir_ / path : path).lexically_normal();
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

Status SideFiles::write() const {
  std::vector<io::PendingFile> files;
  for (const Pending& p : pending_) {
    std::error_code ec;
    std::filesystem::create_directories(p.path.parent_path(), ec);
    if (ec) return fail(p.path.string(), ": cannot make its folder: ", ec.message());
    files.push_back({p.path, std::span<const char>(p.bytes.data(), p.bytes.size())});
  }
  return io::write_files_atomic(files);
}

}  // namespace skelpipe
