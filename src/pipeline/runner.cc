#include "skelpipe/pipeline/runner.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "skelpipe/io/asset_files.h"
#include "skelpipe/io/atomic_file.h"
#include "skelpipe/stages/resample.h"  // count_keys
#include "skelpipe/util/file_identity.h"

namespace skelpipe {
namespace io {
// XXH64 of 64-bit words (src/io/source_document.h, which is private to io/ as it sees tinygltf).
std::uint64_t hash_doubles(std::span<const double> values);
}  // namespace io

std::string_view to_string(FileStatus status) {
  switch (status) {
    case FileStatus::ok: return "ok";
    case FileStatus::failed: return "failed";
    case FileStatus::skipped: return "skipped";
    case FileStatus::planned: return "planned";
    case FileStatus::not_started: return "not started";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Keys per animation, counted as the stages count them (stages/resample.h: samplers a channel
// uses), so that the report's totals and the stages' figures agree.
std::vector<AnimationKeys> count_keys(const Scene& scene) {
  std::vector<AnimationKeys> out;
  for (const Animation& a : scene.animations) {
    const std::size_t keys = skelpipe::count_keys(a).total();
    out.push_back({a.name, keys, keys});
  }
  return out;
}

void run_one(const Pipeline& pipeline, const std::filesystem::path& input_base, WriteClaims& claims,
             FileResult& result) {
  const auto start = Clock::now();
  Job job{result.input, result.output, std::nullopt, input_base, {}};
  for (const StageInstance& stage : pipeline.stages) {
    StageTiming timing{stage.name, 0, {}};
    RunContext ctx{timing.report, pipeline.folder(), &claims};
    const auto t0 = Clock::now();
    Status s = stage.stage->run(job, ctx);
    timing.seconds = seconds_since(t0);
    if (stage.name == "load" && job.asset) result.keys = count_keys(job.asset->scene);
    job.done.push_back(std::move(timing));
    if (!s) {
      result.status = FileStatus::failed;
      // Every error names the file: the reader's already do, a stage's own are about the job.
      std::string message = s.error().message();
      if (message.rfind(job.input.string(), 0) != 0) message = job.input.string() + ": " + message;
      result.error = message + " (in stage '" + stage.name + "' at " + stage.where + ")";
      break;
    }
  }
  result.stages = std::move(job.done);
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

// ---- Up-to-date records (see runner.h) ----

std::string absolute_text(const std::filesystem::path& p) {
  return std::filesystem::absolute(p).lexically_normal().generic_string();
}

std::optional<std::string> read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return std::nullopt;
  return bytes;
}

// {"path", "size", "xxh64"} of a file's contents; nullopt when it cannot be read.
std::optional<nlohmann::json> content_stamp(const std::filesystem::path& file) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  std::ifstream in(file, std::ios::binary);
  if (ec || !in) return std::nullopt;
  // Read straight into 64-bit words, zero-padded (the size, recorded too, tells the tail apart).
  std::vector<double> words(static_cast<std::size_t>((size + 7) / 8), 0.0);
  in.read(reinterpret_cast<char*>(words.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) return std::nullopt;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(io::hash_doubles(words)));
  return nlohmann::json{{"path", absolute_text(file)}, {"size", size}, {"xxh64", hex}};
}

// {"path", "size", "mtime_ns", "inode"} of an output as it stands; nullopt when it is missing.
std::optional<nlohmann::json> output_stamp(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  const long long mtime_ns = static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  return nlohmann::json{{"path", absolute_text(file)}, {"size", static_cast<long long>(st.st_size)},
                        {"mtime_ns", mtime_ns}, {"inode", static_cast<unsigned long long>(st.st_ino)}};
}

// A file an asset refers to that does not exist (an image the writer warned about): recorded as
// missing, so that the output is up to date while it stays missing, and reruns once it appears.
nlohmann::json missing_stamp(const std::filesystem::path& file) {
  return nlohmann::json{{"path", absolute_text(file)}, {"missing", true}};
}

// The text a record is stored as. Paths and option values are bytes, not always UTF-8 (a Latin-1
// file name): they are stored with U+FFFD in place of a bad byte, never thrown over.
std::string record_text(const nlohmann::json& record) {
  return record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// What made an output, without the output's own stamps: nullopt when a file it needs is unreadable
// (the input itself, or a part of it that exists but cannot be read).
std::optional<nlohmann::json> inputs_record(const Pipeline& pipeline, const PlannedFile& file,
                                            const RunOptions& options) {
  using nlohmann::json;
  json inputs = json::array(), named = json::array(), stages = json::array();
  const std::vector<std::filesystem::path> parts = asset_files(file.input);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto stamp = content_stamp(parts[i]);
    if (!stamp && i > 0 && !std::filesystem::exists(parts[i])) stamp = missing_stamp(parts[i]);
    if (!stamp) return std::nullopt;
    inputs.push_back(*stamp);
  }
  auto config = content_stamp(pipeline.file);
  if (!config) return std::nullopt;
  for (const StageInstance& stage : pipeline.stages) {
    stages.push_back({{"stage", stage.name}, {"options", stage.options}});
    for (const std::filesystem::path& f : stage.files) {
      auto stamp = content_stamp(f);
      if (!stamp) return std::nullopt;
      named.push_back(*stamp);
    }
  }
  return json{{"format", "skelpipe-state/1"}, {"version", options.version}, {"pipeline", *config},
              {"stages", stages}, {"named_files", named}, {"inputs", inputs}};
}

// The output's stamps (the main file and its sidecars); nullopt when one is missing.
std::optional<nlohmann::json> outputs_record(const std::filesystem::path& output) {
  nlohmann::json out = nlohmann::json::array();
  const std::vector<std::filesystem::path> parts = asset_files(output);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto stamp = output_stamp(parts[i]);
    if (!stamp && i > 0 && !std::filesystem::exists(parts[i])) stamp = missing_stamp(parts[i]);
    if (!stamp) return std::nullopt;
    out.push_back(*stamp);
  }
  return out;
}

// True when the record stored for `output` is `record` with the output's stamps as they are now.
bool matches_stored(nlohmann::json record, const std::filesystem::path& output) {
  auto stored_text = read_bytes(state_path(output));
  if (!stored_text) return false;
  auto outputs = outputs_record(output);
  if (!outputs) return false;
  record["outputs"] = *outputs;
  // As text, written as write_record() writes it: equal text, equal record.
  return *stored_text == record_text(record);
}

// Writes the record of a finished output; a failure only costs a rerun next time.
void write_record(nlohmann::json record, const std::filesystem::path& output) {
  auto outputs = outputs_record(output);
  if (!outputs) return;
  record["outputs"] = *outputs;
  const std::filesystem::path path = state_path(output);
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);  // concurrent creation is fine
  if (ec) return;
  (void)io::write_file_atomic(path, record_text(record));
}

}  // namespace

std::vector<std::filesystem::path> asset_files(const std::filesystem::path& file) {
  std::vector<std::filesystem::path> files;
  for (const NamedFile& f : io::files_read(std::span<const std::filesystem::path>(&file, 1)))
    files.push_back(f.path);
  return files;
}

std::filesystem::path state_path(const std::filesystem::path& output) {
  return output.parent_path() / ".skelpipe-state" / (output.filename().string() + ".json");
}

bool up_to_date(const Pipeline& pipeline, const PlannedFile& file, const RunOptions& options) {
  auto record = inputs_record(pipeline, file, options);
  return record && matches_stored(*record, file.output);
}

Result<std::vector<PlannedFile>> plan_run(const Pipeline& pipeline, const RunOptions& options) {
  std::vector<InputFile> inputs;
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
  if (options.output)
    if (Status s = check_output_extension(tpl, "--output:"); !s) return s.error();
  // Every shard plans every input, so that what one shard writes is checked against what the
  // others read and write too.
  const std::filesystem::path out_base = options.output ? std::filesystem::current_path() : pipeline.folder();
  std::vector<PlannedFile> plan;
  std::vector<std::filesystem::path> input_paths;
  std::map<std::string, std::filesystem::path> claimed;  // file_identity(output) -> input
  std::vector<NamedFile> written;                        // every file of every output
  std::vector<std::size_t> output_files;                 // how many of `written` each output has
  std::vector<NamedFile> records;                        // each output's .skelpipe-state record
  for (const InputFile& in : inputs) {
    const std::filesystem::path& input = in.path;
    input_paths.push_back(input);
    PlannedFile f{input, {}, in.base};
    if (writes) {
      // {dir} is the input's folder below its base, whatever the working directory and however
      // the pipeline file was named; the output is written relative to the working directory
      // when the pipeline was named relative to it, as its inputs are.
      auto out = output_path(tpl, std::filesystem::absolute(input), std::filesystem::absolute(in.base));
      if (!out) return out.error().at(output_where);
      if (Status s = check_output_extension(out->string(), "output"); !s)  // {ext} of an odd input
        return s.error().at(input.string()).at(output_where);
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
      // Its up-to-date record is a write of the run too (after the sidecar check's range).
      records.push_back({state_path(f.output), "up-to-date record of output " + f.output.string()});
    }
    plan.push_back(std::move(f));
  }
  // No write may replace a file the run reads (an input, or a buffer or image one refers to), nor
  // another output's file; `overwrite: true` does not change that. Only then the sidecars that
  // exist: what `overwrite` decides.
  const std::vector<NamedFile> read = io::files_read(input_paths);
  written.insert(written.end(), records.begin(), records.end());
  if (auto clash = find_write_clash(read, written)) return fail(output_where, ": ", *clash);
  // Only this shard's own outputs: another shard may be writing its sidecars right now.
  const auto shards = static_cast<std::size_t>(options.shard.count);
  for (std::size_t i = 0, first = 0; i < output_files.size(); first += output_files[i++])
    if (i % shards == static_cast<std::size_t>(options.shard.index))
      if (Status s = io::check_sidecars(std::span(written).subspan(first, output_files[i]), pipeline.overwrite); !s)
        return fail(output_where, ": ", s.error().message(), ", or set `overwrite: true`");
  if (!options.report.empty()) {
    const std::filesystem::path report(options.report);
    written.push_back({report, "run report --report"});
    // The report may not replace the pipeline file or a file a stage reads (a rules file) either.
    std::vector<NamedFile> report_reads = read;
    report_reads.push_back({pipeline.file, "pipeline file " + pipeline.file.string()});
    for (const StageInstance& stage : pipeline.stages)
      for (const std::filesystem::path& f : stage.files)
        report_reads.push_back({f, "file " + f.string() + " of stage '" + stage.name + "'"});
    if (auto clash = find_write_clash(report_reads, written)) return fail("--report: ", *clash);
    // Its folder is made when the report is written, as an output's is: what exists of it now must
    // be folders.
    std::error_code ec;
    for (std::filesystem::path at = std::filesystem::absolute(report, ec).parent_path();; at = at.parent_path()) {
      if (std::filesystem::exists(at, ec)) {
        if (!std::filesystem::is_directory(at, ec))
          return fail("--report: ", report.string(), ": cannot make its folder: ", at.string(), " is not a folder");
        break;
      }
      if (at == at.parent_path()) break;
    }
  }
  return shard(plan, options.shard.index, options.shard.count);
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
  // What stages write besides the outputs (exports) may replace none of the run's inputs, outputs
  // or its report, nor be written by two inputs: the stages claim their files here.
  std::vector<std::filesystem::path> input_paths;
  for (const PlannedFile& f : plan) input_paths.push_back(f.input);
  std::vector<NamedFile> reserved = io::files_read(input_paths);
  for (const PlannedFile& f : plan)
    if (!f.output.empty())
      for (NamedFile& o : io::planned_output_files(f.input, f.output)) reserved.push_back(std::move(o));
  if (!options.report.empty()) reserved.push_back({options.report, "run report --report"});
  WriteClaims claims(reserved);

  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};  // on_error: stop, after a failure
  std::mutex progress_mutex;
  std::size_t done = 0;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= plan.size()) return;
      FileResult& r = summary.files[i];
      // The record is taken before the run: an input edited meanwhile makes the output stale.
      std::optional<nlohmann::json> record;
      const bool started = !(options.interrupted && options.interrupted->load()) && !stop.load();
      if (started && !r.output.empty()) record = inputs_record(pipeline, plan[i], options);
      if (!started) {
        r.status = FileStatus::not_started;
      } else if (!options.force && record && matches_stored(*record, r.output)) {
        r.status = FileStatus::skipped;
      } else if (options.dry_run) {
        r.status = FileStatus::planned;
      } else {
        // A stage that throws (a bug) fails its file, not the whole -j N batch.
        try {
          run_one(pipeline, plan[i].base, claims, r);
        } catch (const std::exception& e) {
          r.status = FileStatus::failed;
          r.error = r.input.string() + ": internal error: " + e.what();
        }
        if (r.status == FileStatus::ok && record) write_record(std::move(*record), r.output);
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
    summary.planned += r.status == FileStatus::planned;
    summary.not_started += r.status == FileStatus::not_started;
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
      json figures = json::object(), labels = json::object();
      for (const Figure& f : s.report.figures) {
        figures[f.name] = f.value;
        if (!f.label.empty()) labels[f.name] = f.label;
      }
      json warnings = json::array();
      for (const StageWarning& w : s.report.warnings)
        warnings.push_back({{"code", w.code},
                            {"severity", to_string(w.severity)},
                            {"path", w.path},
                            {"time_s", w.time_s ? json(*w.time_s) : json(nullptr)},
                            {"message", w.message},
                            {"text", w.text()}});
      json stage = {{"stage", s.stage}, {"seconds", s.seconds}, {"figures", figures}, {"warnings", warnings}};
      if (!labels.empty()) stage["labels"] = labels;  // "worst_node": the node's name
      if (!s.report.files.empty()) {
        json written = json::array();
        for (const std::filesystem::path& f : s.report.files) written.push_back(f.string());
        stage["files"] = std::move(written);  // side files: twists' .npz, report's pages
      }
      stages.push_back(std::move(stage));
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
                             {"not_started", summary.not_started}, {"total", summary.files.size()}}},
                 {"files", files}};
  return report.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace skelpipe
