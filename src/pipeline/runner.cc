#include "skelpipe/pipeline/runner.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "skelpipe/io/asset_files.h"
#include "skelpipe/util/file_identity.h"

namespace skelpipe {

std::string_view to_string(FileStatus status) {
  switch (status) {
    case FileStatus::ok: return "ok";
    case FileStatus::failed: return "failed";
    case FileStatus::skipped: return "skipped";
    case FileStatus::planned: return "planned";
    case FileStatus::interrupted: return "interrupted";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::vector<AnimationKeys> count_keys(const Scene& scene) {
  std::vector<AnimationKeys> out;
  for (const Animation& a : scene.animations) {
    std::size_t keys = 0;
    for (const Sampler& s : a.samplers) keys += s.key_count();
    out.push_back({a.name, keys, keys});
  }
  return out;
}

// An output newer than both its input and the pipeline file needs no rerun.
bool up_to_date(const std::filesystem::path& output, const std::filesystem::path& input,
                const std::filesystem::path& pipeline) {
  std::error_code ec;
  auto out_time = std::filesystem::last_write_time(output, ec);
  if (ec) return false;
  auto in_time = std::filesystem::last_write_time(input, ec);
  if (ec) return false;
  auto cfg_time = std::filesystem::last_write_time(pipeline, ec);
  if (ec) return false;
  return out_time > in_time && out_time > cfg_time;
}

void run_one(const Pipeline& pipeline, FileResult& result, const std::atomic<bool>* interrupted) {
  const auto start = Clock::now();
  Job job{result.input, result.output, std::nullopt};
  for (const StageInstance& stage : pipeline.stages) {
    if (interrupted && interrupted->load()) {
      result.status = FileStatus::interrupted;
      break;
    }
    StageTiming timing{stage.name, 0, {}};
    RunContext ctx{timing.report, pipeline.folder()};
    const auto t0 = Clock::now();
    Status s = stage.stage->run(job, ctx);
    timing.seconds = seconds_since(t0);
    if (stage.name == "load" && job.asset) result.keys = count_keys(job.asset->scene);
    result.stages.push_back(std::move(timing));
    if (!s) {
      result.status = FileStatus::failed;
      // Every error names the file: the reader's already do, a stage's own are about the job.
      std::string message = s.error().message();
      if (message.rfind(job.input.string(), 0) != 0) message = job.input.string() + ": " + message;
      result.error = message + " (in stage '" + stage.name + "' at " + stage.where + ")";
      break;
    }
  }
  if (result.status == FileStatus::planned) {
    result.status = FileStatus::ok;
    if (job.asset) {
      std::vector<AnimationKeys> after = count_keys(job.asset->scene);
      for (std::size_t i = 0; i < result.keys.size() && i < after.size(); ++i)
        result.keys[i].after = after[i].after;
    }
  }
  result.seconds = seconds_since(start);
}

}  // namespace

Result<std::vector<PlannedFile>> plan_run(const Pipeline& pipeline, const RunOptions& options) {
  std::vector<std::filesystem::path> inputs;
  if (!options.inputs.empty()) {
    auto expanded = expand_inputs(options.inputs, std::filesystem::current_path());
    if (!expanded) return expanded.error().at("--input");
    inputs = std::move(*expanded);
  } else {
    if (pipeline.inputs.empty())
      return fail(pipeline.file.string(), ": no `inputs` in the file and none given with --input");
    auto expanded = expand_inputs(pipeline.inputs, pipeline.folder());
    if (!expanded) return expanded.error().at(pipeline.inputs_where + ": inputs");
    inputs = std::move(*expanded);
  }

  const bool writes = !pipeline.output.empty() || options.output.has_value();
  const std::string tpl = options.output.value_or(pipeline.output);
  const std::string output_where = options.output ? "--output" : pipeline.output_where;
  if (options.output) {
    std::string ext = std::filesystem::path(tpl).extension().string();
    if (ext != ".glb" && ext != ".gltf")
      return fail("--output: must end in .glb or .gltf, got \"", tpl, "\"");
  }
  // Every shard plans every input, so that what one shard writes is checked against what the
  // others read and write too.
  const std::filesystem::path out_base = options.output ? std::filesystem::current_path() : pipeline.folder();
  std::vector<PlannedFile> plan;
  std::map<std::string, std::filesystem::path> claimed;  // file_identity(output) -> input
  std::vector<NamedFile> written;                        // every file of every output
  std::vector<std::size_t> output_files;                 // how many of `written` each output has
  for (const std::filesystem::path& input : inputs) {
    PlannedFile f{input, {}};
    if (writes) {
      // Built absolute, so that {dir} is the input's real folder whatever the working directory
      // and however the pipeline file was named; then written relative to the working directory
      // when the pipeline was named relative to it, as its inputs are.
      auto out = output_path(tpl, std::filesystem::absolute(input));
      if (!out) return out.error().at(output_where);
      f.output = (out->is_relative() ? std::filesystem::absolute(out_base) / *out : *out).lexically_normal();
      if (!options.output && pipeline.folder().is_relative())
        f.output = f.output.lexically_proximate(std::filesystem::current_path());
      auto [it, inserted] = claimed.emplace(file_identity(f.output), input);
      if (!inserted)
        return fail(output_where, ": inputs ", it->second.string(), " and ", input.string(), " both map to ",
                    f.output.string());
      const std::vector<NamedFile> files = io::planned_output_files(input, f.output);
      written.insert(written.end(), files.begin(), files.end());
      output_files.push_back(files.size());
    }
    plan.push_back(std::move(f));
  }
  // No write may replace a file the run reads (an input, or a buffer or image one refers to), nor
  // another output's file; `overwrite: true` does not change that. Only then the sidecars that
  // exist: what `overwrite` decides.
  const std::vector<NamedFile> read = io::files_read(inputs);
  if (auto clash = find_write_clash(read, written)) return fail(output_where, ": ", *clash);
  for (std::size_t i = 0, first = 0; i < output_files.size(); first += output_files[i++])
    if (Status s = io::check_sidecars(std::span(written).subspan(first, output_files[i]), pipeline.overwrite); !s)
      return fail(output_where, ": ", s.error().message(), ", or set `overwrite: true`");
  if (!options.report.empty()) {
    const std::filesystem::path report(options.report);
    written.push_back({report, "run report --report"});
    if (auto clash = find_write_clash(read, written)) return fail("--report: ", *clash);
    const std::filesystem::path folder = report.has_parent_path() ? report.parent_path() : ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
      return fail("--report: ", report.string(), ": folder ", folder.string(), " does not exist");
  }

  const std::vector<std::filesystem::path> mine = shard(inputs, options.shard.index, options.shard.count);
  std::vector<PlannedFile> sharded;
  for (std::size_t i = 0, k = 0; i < plan.size() && k < mine.size(); ++i)
    if (plan[i].input == mine[k]) {
      sharded.push_back(std::move(plan[i]));
      ++k;
    }
  return sharded;
}

RunSummary run_pipeline(const Pipeline& pipeline, const std::vector<PlannedFile>& plan,
                        const RunOptions& options, const ProgressFn& progress) {
  const auto start = Clock::now();
  RunSummary summary;
  summary.files.resize(plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    summary.files[i].input = plan[i].input;
    summary.files[i].output = plan[i].output;
  }
  int jobs = options.jobs > 0 ? options.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(plan.size(), 1))));
  summary.jobs = jobs;

  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};  // on_error: stop, after a failure
  std::mutex progress_mutex;
  std::size_t done = 0;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= plan.size()) return;
      FileResult& r = summary.files[i];
      if (options.dry_run) {
        r.status = FileStatus::planned;
      } else if ((options.interrupted && options.interrupted->load()) || stop.load()) {
        r.status = FileStatus::interrupted;
      } else if (!options.force && !r.output.empty() && up_to_date(r.output, r.input, pipeline.file)) {
        r.status = FileStatus::skipped;
      } else {
        run_one(pipeline, r, options.interrupted);
        if (r.status == FileStatus::failed && pipeline.on_error == OnError::stop) stop = true;
      }
      std::lock_guard lock(progress_mutex);
      ++done;
      if (progress) progress(r, done, plan.size());
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();

  for (const FileResult& r : summary.files) {
    summary.ok += r.status == FileStatus::ok;
    summary.failed += r.status == FileStatus::failed;
    summary.skipped += r.status == FileStatus::skipped;
    summary.interrupted += r.status == FileStatus::interrupted;
  }
  summary.seconds = seconds_since(start);
  return summary;
}

std::string report_json(const Pipeline& pipeline, const RunSummary& summary) {
  using nlohmann::json;
  json files = json::array();
  for (const FileResult& r : summary.files) {
    json stages = json::array();
    for (const StageTiming& s : r.stages) {
      json figures = json::object();
      for (const Figure& f : s.report.figures) figures[f.name] = f.value;
      stages.push_back({{"stage", s.stage}, {"seconds", s.seconds}, {"figures", figures},
                        {"warnings", s.report.warnings}});
    }
    json keys = json::array();
    for (const AnimationKeys& k : r.keys)
      keys.push_back({{"animation", k.name}, {"keys_before", k.before}, {"keys_after", k.after}});
    json f = {{"input", r.input.string()},
              {"output", r.output.empty() ? json(nullptr) : json(r.output.string())},
              {"status", to_string(r.status)},
              {"seconds", r.seconds},
              {"stages", stages},
              {"animations", keys}};
    if (!r.error.empty()) f["error"] = r.error;
    files.push_back(std::move(f));
  }
  json report = {{"format", "skelpipe-run-report/1"},
                 {"pipeline", pipeline.file.string()},
                 {"jobs", summary.jobs},
                 {"seconds", summary.seconds},
                 {"counts", {{"ok", summary.ok}, {"failed", summary.failed}, {"skipped", summary.skipped},
                             {"interrupted", summary.interrupted}, {"total", summary.files.size()}}},
                 {"files", files}};
  return report.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace skelpipe
