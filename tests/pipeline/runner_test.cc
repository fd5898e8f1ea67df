// Planning and running a pipeline over a temporary tree of fixture copies
// (include/skelpipe/pipeline/runner.h): outputs, clashes, skipping, failures, interruption, report.
#include "skelpipe/pipeline/runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "skelpipe/io/gltf_reader.h"
#include "skelpipe/io/gltf_writer.h"

#include "support/file_bytes.h"
#include "support/temp_dir.h"

namespace skelpipe {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = SKELPIPE_FIXTURES_DIR;

using skelpipe::testing::TempDir;

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "expected to contain " << (part) << ":\n  " << (text)

// Every file below `dir`, recursively (for "no temporary file left" checks).
std::vector<fs::path> all_files(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file()) out.push_back(it->path());
  return out;
}

bool any_temporary(const fs::path& dir) {
  for (const fs::path& f : all_files(dir))
    if (f.filename().string().find(".skelpipe-tmp") != std::string::npos) return true;
  return false;
}

// clips/c0.gltf .. clips/c{n-1}.gltf: copies of the arm fixture; pipeline in the tree's root.
class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    registry_ = StageRegistry();
    register_builtin_stages(registry_);
    fs::create_directories(dir.path() / "clips");
    for (int i = 0; i < 4; ++i) {
      fs::copy_file(kFixtures / "two_bone_arm.gltf", clip(i));
      backdate(clip(i));
    }
  }
  // File times have the granularity of the kernel's clock tick: an input written in the same tick
  // as its output would look as new as it. The test's own files are made ten seconds old.
  static void backdate(const fs::path& file) {
    fs::last_write_time(file, fs::file_time_type::clock::now() - std::chrono::seconds(10));
  }
  fs::path clip(int i) const { return dir.path() / "clips" / ("c" + std::to_string(i) + ".gltf"); }
  fs::path out(int i) const { return dir.path() / "out" / ("c" + std::to_string(i) + ".glb"); }

  Pipeline pipeline(const std::string& extra = "", const std::string& output = "out/{stem}.glb",
                    const std::string& stages = "  - passthrough: {}\n",
                    std::vector<OptionOverride> overrides = {}) {
    const fs::path file = dir.path() / "p.yaml";
    std::ofstream(file) << "version: 1\ninputs: [\"clips\"]\noutput: \"" << output << "\"\n" << extra
                        << "stages:\n  - load: {}\n" << stages << "  - write: {}\n";
    backdate(file);
    auto p = load_pipeline(file, registry_, overrides);
    if (!p) {
      ADD_FAILURE() << p.error().message();
      return Pipeline{};
    }
    return std::move(*p);
  }
  std::vector<PlannedFile> plan(const Pipeline& p, const RunOptions& o = {}) {
    auto r = plan_run(p, o);
    if (!r) {
      ADD_FAILURE() << r.error().message();
      return {};
    }
    return *r;
  }
  // Plans and runs `p` once, every file ok (the outputs and records a test then works on).
  std::vector<PlannedFile> first_run(const Pipeline& p, const RunOptions& o) {
    std::vector<PlannedFile> files = plan(p, o);
    RunSummary s = run_pipeline(p, files, o);
    EXPECT_EQ(s.ok, static_cast<int>(files.size())) << report_json(p, s);
    return files;
  }
  void corrupt(int i) const {
    std::ofstream(clip(i), std::ios::trunc) << "{ \"asset\": ";
    backdate(clip(i));
  }

  TempDir dir;
  StageRegistry registry_;
};

TEST_F(Batch, PlansEveryInputSortedWithOutputsBesideThePipeline) {
  Pipeline p = pipeline();
  auto files = plan(p);
  ASSERT_EQ(files.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(files[static_cast<std::size_t>(i)].input, clip(i).lexically_normal());
    EXPECT_EQ(files[static_cast<std::size_t>(i)].output, out(i).lexically_normal());
  }
}

TEST_F(Batch, PlansOnlyTheShard) {
  Pipeline p = pipeline();
  RunOptions o;
  o.shard = {1, 3};
  auto files = plan(p, o);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].input, clip(1).lexically_normal());
}

TEST_F(Batch, PlansTheInputsOfTheOptionsInsteadOfTheFile) {
  Pipeline p = pipeline();
  RunOptions o;
  o.inputs = {clip(2).string()};
  auto files = plan(p, o);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].input, clip(2).lexically_normal());
}

TEST_F(Batch, PlansTheOutputTemplateOfTheOptions) {
  Pipeline p = pipeline();
  RunOptions o;
  o.output = (dir.path() / "elsewhere" / "{stem}.gltf").string();
  auto files = plan(p, o);
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0].output, (dir.path() / "elsewhere" / "c0.gltf").lexically_normal());
}

TEST_F(Batch, RejectsTwoInputsMappingToOneOutputAtTheOutput) {
  Pipeline p = pipeline("", "out/all.glb");
  auto r = plan_run(p, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message().rfind(p.output_where + ": ", 0), 0u) << r.error().message();
  EXPECT_CONTAINS(r.error().message(), "both map to");
  EXPECT_CONTAINS(r.error().message(), "c0.gltf");
  EXPECT_CONTAINS(r.error().message(), "c1.gltf");
}

TEST_F(Batch, RejectsAnOutputThatIsItsOwnInput) {
  Pipeline p = pipeline("", "clips/{stem}.gltf");
  auto r = plan_run(p, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message().rfind(p.output_where + ": ", 0), 0u) << r.error().message();
  EXPECT_CONTAINS(r.error().message(), "c0.gltf (input ");
  EXPECT_CONTAINS(r.error().message(), "skelpipe never replaces a file it reads");
}

// Changed with issue 10: `overwrite: true` used to let an output replace its own input; no write
// may replace a file the run reads any more, whatever `overwrite` says.
TEST_F(Batch, RejectsAnOutputThatIsItsOwnInputEvenWithOverwrite) {
  Pipeline p = pipeline("overwrite: true\n", "clips/{stem}.gltf");
  auto r = plan_run(p, {});
  ASSERT_FALSE(r);
  EXPECT_CONTAINS(r.error().message(), "skelpipe never replaces a file it reads");
}

TEST_F(Batch, RejectsAnUpToDateRecordThatWouldReplaceAnInput) {
  // The record of output x.glb is .skelpipe-state/x.glb.json beside it: a file the run reads
  // there (named directly, so any name) is never replaced by it.
  const fs::path input = dir.path() / ".skelpipe-state" / "x.glb.json";
  fs::create_directories(input.parent_path());
  fs::copy_file(clip(1), input);
  Pipeline p = pipeline();
  RunOptions o;
  o.inputs = {input.string()};
  o.output = (dir.path() / "x.glb").string();
  auto r = plan_run(p, o);
  ASSERT_FALSE(r);
  EXPECT_CONTAINS(r.error().message(), "up-to-date record of output");
  EXPECT_CONTAINS(r.error().message(), "never replaces a file it reads");
}

TEST_F(Batch, RejectsAnOutputOntoItsInputThroughAHardLinkOrASymlinkedFolder) {
  fs::create_directories(dir.path() / "hard");
  fs::create_hard_link(clip(2), dir.path() / "hard" / "c2.gltf");
  fs::create_directory_symlink(dir.path() / "clips", dir.path() / "alias");
  for (const char* tpl : {"hard/{stem}.gltf", "alias/{stem}.glb", "alias/../clips/{stem}.gltf"}) {
    SCOPED_TRACE(tpl);
    auto r = plan_run(pipeline("", tpl), {});
    if (std::string(tpl).ends_with(".glb")) {  // alias/c0.glb is no input file
      EXPECT_TRUE(r) << r.error().message();
      continue;
    }
    ASSERT_FALSE(r);
    EXPECT_CONTAINS(r.error().message(), "never replaces a file it reads");
  }
}

TEST_F(Batch, RejectsABinSidecarOntoAnotherInputsBuffer) {
  // clips/c1.gltf keeps its buffer in out/c0.bin, which is where c0's output puts its .bin.
  auto asset = io::read_gltf(clip(1));
  ASSERT_TRUE(asset) << asset.error().message();
  fs::create_directories(dir.path() / "out");
  ASSERT_TRUE(io::write_gltf(*asset, dir.path() / "out" / "c0.gltf"));
  std::string text = skelpipe::testing::file_bytes(dir.path() / "out" / "c0.gltf");
  const std::size_t at = text.find("\"uri\": \"c0.bin\"");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 15, "\"uri\": \"../out/c0.bin\"");
  std::ofstream(clip(1), std::ios::trunc) << text;
  fs::remove(dir.path() / "out" / "c0.gltf");
  ASSERT_TRUE(io::read_gltf(clip(1))) << "c1 reads its buffer from out/c0.bin";

  for (bool overwrite : {false, true}) {
    auto r = plan_run(pipeline(overwrite ? "overwrite: true\n" : "", "out/{stem}.gltf"), {});
    ASSERT_FALSE(r);
    EXPECT_CONTAINS(r.error().message(), "c0.bin (the .bin of output ");
    EXPECT_CONTAINS(r.error().message(), "c0.bin (buffers[0] of input ");
    EXPECT_CONTAINS(r.error().message(), "c1.gltf)");
  }
  EXPECT_TRUE(plan_run(pipeline("", "out/{stem}.glb"), {})) << "a .glb has no sidecar";
}

TEST_F(Batch, RefusesAnUnclaimedSidecarUnlessOverwrite) {
  fs::create_directories(dir.path() / "out");
  std::ofstream(dir.path() / "out" / "c0.bin") << "the user's";
  auto r = plan_run(pipeline("", "out/{stem}.gltf"), {});
  ASSERT_FALSE(r);
  EXPECT_CONTAINS(r.error().message(), "c0.bin (the .bin of output ");
  EXPECT_CONTAINS(r.error().message(), "overwrite: true");
  EXPECT_TRUE(plan_run(pipeline("overwrite: true\n", "out/{stem}.gltf"), {}));
}

TEST_F(Batch, ChecksTheReportBeforeAnythingRuns) {
  Pipeline p = pipeline();
  RunOptions o;
  o.report = clip(3).string();
  auto r = plan_run(p, o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message().rfind("--report: ", 0), 0u) << r.error().message();
  EXPECT_CONTAINS(r.error().message(), "input ");
  o.report = out(1).string();
  r = plan_run(p, o);
  ASSERT_FALSE(r);
  EXPECT_CONTAINS(r.error().message(), "which the same run writes");
  // A folder that does not exist yet is made when the report is written (as out/ by command 1);
  // one that cannot be made, because a file stands in its way, is refused up front.
  o.report = (dir.path() / "missing" / "run.json").string();
  EXPECT_TRUE(plan_run(p, o));
  o.report = (clip(3) / "run.json").string();
  r = plan_run(p, o);
  ASSERT_FALSE(r);
  EXPECT_CONTAINS(r.error().message(), "is not a folder");
  o.report = (dir.path() / "run.json").string();
  EXPECT_TRUE(plan_run(p, o));
}

TEST_F(Batch, RejectsAnUnknownPlaceholderAtTheOutput) {
  Pipeline p = pipeline("", "out/{base}.glb");
  auto r = plan_run(p, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message().rfind(p.output_where + ": ", 0), 0u) << r.error().message();
  EXPECT_CONTAINS(r.error().message(), "{base}");
}

TEST_F(Batch, RejectsInputsMatchingNothingAtTheInputs) {
  fs::remove_all(dir.path() / "clips");
  fs::create_directories(dir.path() / "clips");
  Pipeline p = pipeline();
  auto r = plan_run(p, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message().rfind(p.inputs_where + ": ", 0), 0u) << r.error().message();
  EXPECT_CONTAINS(r.error().message(), "\"clips\"");
}

TEST_F(Batch, RunsEveryFileAndWritesCompleteOutputs) {
  Pipeline p = pipeline("on_error: continue\n");
  RunOptions o;
  o.jobs = 2;
  auto files = plan(p, o);
  RunSummary s = run_pipeline(p, files, o);
  EXPECT_EQ(s.ok, 4);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.jobs, 2);
  ASSERT_EQ(s.files.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const FileResult& r = s.files[static_cast<std::size_t>(i)];
    EXPECT_EQ(r.status, FileStatus::ok) << r.error;
    EXPECT_EQ(r.input, clip(i).lexically_normal());
    ASSERT_EQ(r.stages.size(), 3u);
    EXPECT_EQ(r.stages[0].stage, "load");
    EXPECT_EQ(r.stages[1].stage, "passthrough");
    EXPECT_EQ(r.stages[2].stage, "write");
    for (const StageTiming& t : r.stages) EXPECT_GE(t.seconds, 0) << t.stage;
    ASSERT_FALSE(r.keys.empty());
    for (const AnimationKeys& k : r.keys) {
      EXPECT_GT(k.before, 0u) << k.name;
      EXPECT_EQ(k.before, k.after) << k.name;  // passthrough changes nothing
    }
    auto back = io::read_gltf(out(i));
    EXPECT_TRUE(back) << (back ? "" : back.error().message());
  }
  EXPECT_FALSE(any_temporary(dir.path()));
}

TEST_F(Batch, UsesNoMoreWorkersThanFiles) {
  Pipeline p = pipeline();
  RunOptions o;
  o.jobs = 16;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  EXPECT_EQ(s.jobs, 4);
}

TEST_F(Batch, CallsProgressOncePerFile) {
  Pipeline p = pipeline();
  RunOptions o;
  o.jobs = 2;
  std::vector<std::size_t> done;
  RunSummary s = run_pipeline(p, plan(p, o), o, [&](const FileResult&, std::size_t d, std::size_t total) {
    EXPECT_EQ(total, 4u);
    done.push_back(d);
  });
  EXPECT_EQ(done, (std::vector<std::size_t>{1, 2, 3, 4}));
}

TEST_F(Batch, ContinuesAfterAFailedFileUnderContinue) {
  corrupt(1);
  Pipeline p = pipeline("on_error: continue\n");
  RunOptions o;
  o.jobs = 1;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  EXPECT_EQ(s.ok, 3);
  EXPECT_EQ(s.failed, 1);
  const FileResult& bad = s.files[1];
  EXPECT_EQ(bad.status, FileStatus::failed);
  EXPECT_CONTAINS(bad.error, "c1.gltf");
  EXPECT_CONTAINS(bad.error, "stage 'load'");
  EXPECT_FALSE(fs::exists(out(1)));
  for (int i : {0, 2, 3}) EXPECT_TRUE(fs::exists(out(i))) << i;
  EXPECT_FALSE(any_temporary(dir.path()));
}

TEST_F(Batch, StopsAfterAFailedFileUnderStopAndCallsTheRestNotStarted) {
  corrupt(1);
  Pipeline p = pipeline("on_error: stop\n");
  RunOptions o;
  o.jobs = 1;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  EXPECT_EQ(s.ok, 1);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(s.not_started, 2);
  EXPECT_EQ(s.files[2].status, FileStatus::not_started);
  EXPECT_EQ(s.files[3].status, FileStatus::not_started);
  EXPECT_TRUE(fs::exists(out(0)));
  for (int i : {1, 2, 3}) EXPECT_FALSE(fs::exists(out(i))) << i;
  EXPECT_CONTAINS(report_json(p, s), "\"status\": \"not started\"");
  EXPECT_CONTAINS(report_json(p, s), "\"not_started\": 2");
}

// ---- Up to date (runner.h): a record beside the outputs of what made each one ----

std::vector<FileStatus> statuses(const RunSummary& s) {
  std::vector<FileStatus> out;
  for (const FileResult& r : s.files) out.push_back(r.status);
  return out;
}

const std::vector<FileStatus> kAllSkipped(4, FileStatus::skipped);
const std::vector<FileStatus> kAllOk(4, FileStatus::ok);

void append(const fs::path& file, const std::string& text) { std::ofstream(file, std::ios::app) << text; }

TEST_F(Batch, SkipsUpToDateOutputsAndRerunsWithForce) {
  Pipeline p = pipeline();
  RunOptions o;
  o.jobs = 1;
  auto files = plan(p, o);
  ASSERT_EQ(run_pipeline(p, files, o).ok, 4);
  const auto written = fs::last_write_time(out(0));
  RunSummary again = run_pipeline(p, files, o);
  EXPECT_EQ(statuses(again), kAllSkipped);
  EXPECT_EQ(fs::last_write_time(out(0)), written);
  o.force = true;
  RunSummary forced = run_pipeline(p, files, o);
  EXPECT_EQ(statuses(forced), kAllOk);
}

TEST_F(Batch, KeepsTheRecordBesideTheOutputsNotInsideThem) {
  Pipeline p = pipeline();
  RunOptions o;
  ASSERT_EQ(run_pipeline(p, plan(p, o), o).ok, 4);
  for (int i = 0; i < 4; ++i) {
    const fs::path record = dir.path() / "out" / ".skelpipe-state" / ("c" + std::to_string(i) + ".glb.json");
    EXPECT_EQ(state_path(out(i)), record);
    std::ifstream in(record);
    std::string line;
    ASSERT_TRUE(std::getline(in, line)) << record;
    EXPECT_CONTAINS(line, "\"format\":\"skelpipe-state/1\"");
    EXPECT_CONTAINS(line, clip(i).filename().string());
  }
  std::ifstream glb(out(0), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(glb)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.find("skelpipe-state"), std::string::npos);
}

TEST_F(Batch, StaysUpToDateWhenOnlyFileTimesChange) {
  // Content, not time: a touched input or pipeline file (a checkout, a copy) changes nothing.
  Pipeline p = pipeline();
  RunOptions o;
  auto files = first_run(p, o);
  const auto later = fs::file_time_type::clock::now() + std::chrono::seconds(5);
  fs::last_write_time(clip(2), later);
  fs::last_write_time(p.file, later);
  EXPECT_TRUE(up_to_date(p, files[2], o));
  EXPECT_EQ(statuses(run_pipeline(p, files, o)), kAllSkipped);
  append(clip(2), " ");
  EXPECT_FALSE(up_to_date(p, files[2], o));
  EXPECT_TRUE(up_to_date(p, files[1], o));
}

TEST_F(Batch, RerunsAFileWhoseInputChanged) {
  Pipeline p = pipeline();
  RunOptions o;
  auto files = first_run(p, o);
  append(clip(2), "\n");  // same glTF, other bytes
  backdate(clip(2));      // and older than its output
  RunSummary s = run_pipeline(p, files, o);
  EXPECT_EQ(statuses(s), (std::vector<FileStatus>{FileStatus::skipped, FileStatus::skipped, FileStatus::ok,
                                                  FileStatus::skipped}));
  EXPECT_EQ(statuses(run_pipeline(p, files, o)), kAllSkipped) << "and then it is up to date again";
}

TEST_F(Batch, RerunsAFileWhoseBufferChanged) {
  // c1.gltf with its buffer in c1.bin: a change to the .bin alone makes c1's output stale.
  auto asset = io::read_gltf(clip(1));
  ASSERT_TRUE(asset) << asset.error().message();
  // The writer never writes onto a file the asset was read from: write beside, then move in.
  const fs::path staged = dir.path() / "staged" / clip(1).filename();
  fs::create_directories(staged.parent_path());
  ASSERT_TRUE(io::write_gltf(*asset, staged));
  fs::rename(staged, clip(1));
  fs::rename(fs::path(staged).replace_extension(".bin"), fs::path(clip(1)).replace_extension(".bin"));
  std::vector<fs::path> parts = asset_files(clip(1));
  ASSERT_EQ(parts.size(), 2u);
  ASSERT_EQ(parts[1].extension(), ".bin");
  for (const fs::path& f : parts) backdate(f);
  Pipeline p = pipeline();
  RunOptions o;
  auto files = first_run(p, o);
  ASSERT_EQ(statuses(run_pipeline(p, files, o)), kAllSkipped);
  {
    std::fstream bin(parts[1], std::ios::in | std::ios::out | std::ios::binary);
    bin.seekp(-4, std::ios::end);  // the lowest mantissa byte of the last float (an output key)
    bin.put('\x01');                // same size, one byte changed, every value still finite
  }
  backdate(parts[1]);
  RunSummary s = run_pipeline(p, files, o);
  EXPECT_EQ(statuses(s), (std::vector<FileStatus>{FileStatus::skipped, FileStatus::ok, FileStatus::skipped,
                                                  FileStatus::skipped}))
      << report_json(p, s);
}

TEST_F(Batch, RerunsEverythingWhenThePipelineFileChanges) {
  Pipeline p = pipeline();
  RunOptions o;
  auto files = first_run(p, o);
  append(p.file, "# a comment\n");
  backdate(p.file);
  EXPECT_EQ(statuses(run_pipeline(p, files, o)), kAllOk);
}

TEST_F(Batch, RerunsWhenAnOptionValueDiffersUnderSet) {
  // resample at 30 fps, then --set resample.fps=10 (same file, same times): a rerun; the same
  // --set again: up to date; back to the file's 30 fps: a rerun.
  const std::string stages = "  - resample: { fps: 30 }\n";
  Pipeline at30 = pipeline("", "out/{stem}.glb", stages);
  RunOptions o;
  auto files = plan(at30, o);
  ASSERT_EQ(run_pipeline(at30, files, o).ok, 4);
  ASSERT_EQ(statuses(run_pipeline(at30, files, o)), kAllSkipped);
  Pipeline at10 = pipeline("", "out/{stem}.glb", stages, {{"resample", "fps", "10", ""}});
  EXPECT_EQ(statuses(run_pipeline(at10, files, o)), kAllOk);
  EXPECT_EQ(statuses(run_pipeline(at10, files, o)), kAllSkipped);
  Pipeline again = pipeline("", "out/{stem}.glb", stages);
  EXPECT_EQ(statuses(run_pipeline(again, files, o)), kAllOk);
}

TEST_F(Batch, ATightenedRulesFileFailsTheNextRunInsteadOfSkipping) {
  // The arm's clip is 1 s long. A rules file allowing 10 s passes; tightened to 0.5 s it must
  // fail every file, not skip them as up to date (issue 10: it silently passed).
  const fs::path rules = dir.path() / "rules.yaml";
  const std::string stages = "  - validate: { rules: rules.yaml }\n";
  std::ofstream(rules) << "version: 1\nmax_duration_s: 10\n";
  backdate(rules);
  Pipeline p = pipeline("on_error: continue\n", "out/{stem}.glb", stages);
  RunOptions o;
  auto files = plan(p, o);
  ASSERT_EQ(statuses(run_pipeline(p, files, o)), kAllOk);
  ASSERT_EQ(statuses(run_pipeline(p, files, o)), kAllSkipped);
  std::ofstream(rules, std::ios::trunc) << "version: 1\nmax_duration_s: 0.5\n";
  backdate(rules);
  Pipeline tightened = pipeline("on_error: continue\n", "out/{stem}.glb", stages);
  RunSummary s = run_pipeline(tightened, files, o);
  EXPECT_EQ(s.failed, 4) << report_json(tightened, s);
  for (const FileResult& r : s.files) EXPECT_CONTAINS(r.error, "ANIMATION_TOO_LONG");
}

TEST_F(Batch, RerunsUnderAnotherSkelpipeVersion) {
  Pipeline p = pipeline();
  RunOptions o;
  o.version = "1.0.0";
  auto files = first_run(p, o);
  ASSERT_EQ(statuses(run_pipeline(p, files, o)), kAllSkipped);
  o.version = "1.0.1";
  EXPECT_EQ(statuses(run_pipeline(p, files, o)), kAllOk);
}

TEST_F(Batch, RerunsAFileWhoseOutputWasReplacedOrRemoved) {
  Pipeline p = pipeline();
  RunOptions o;
  auto files = first_run(p, o);
  fs::copy_file(out(0), dir.path() / "copy.glb");
  fs::rename(dir.path() / "copy.glb", out(0));  // same bytes, another file
  fs::remove(out(3));
  EXPECT_EQ(statuses(run_pipeline(p, files, o)),
            (std::vector<FileStatus>{FileStatus::ok, FileStatus::skipped, FileStatus::skipped, FileStatus::ok}));
}

TEST_F(Batch, ConcurrentWorkersAndShardsWritingOneFolderLeaveEveryRecordWhole) {
  // Two "shards" (as two processes of a Slurm array would) run at once, with two workers each,
  // all writing out/ and out/.skelpipe-state/; afterwards every output is up to date.
  for (int i = 4; i < 16; ++i) fs::copy_file(clip(0), dir.path() / "clips" / ("c" + std::to_string(i) + ".gltf"));
  Pipeline p = pipeline();
  RunOptions first, second;
  first.jobs = second.jobs = 2;
  first.shard = {0, 2};
  second.shard = {1, 2};
  auto a = plan(p, first), b = plan(p, second);
  RunSummary sa, sb;
  std::thread ta([&] { sa = run_pipeline(p, a, first); });
  std::thread tb([&] { sb = run_pipeline(p, b, second); });
  ta.join();
  tb.join();
  EXPECT_EQ(sa.ok + sb.ok, 16);
  RunOptions all;
  all.jobs = 2;
  RunSummary again = run_pipeline(p, plan(p, all), all);
  EXPECT_EQ(again.skipped, 16);
  EXPECT_FALSE(any_temporary(dir.path()));
}

TEST_F(Batch, WritesNothingInADryRunAndSaysWhatIsUpToDate) {
  Pipeline p = pipeline();
  RunOptions o;
  auto files = plan(p, o);
  RunOptions dry = o;
  dry.dry_run = true;
  RunSummary first = run_pipeline(p, files, dry);
  EXPECT_EQ(statuses(first), std::vector<FileStatus>(4, FileStatus::planned));
  EXPECT_EQ(first.planned, 4);
  EXPECT_FALSE(fs::exists(dir.path() / "out"));

  ASSERT_EQ(run_pipeline(p, files, o).ok, 4);
  append(clip(1), "\n");
  const std::vector<std::string> before = dir.entries();
  std::vector<fs::file_time_type> times;
  for (const std::string& e : before) times.push_back(fs::last_write_time(dir.path() / e));
  RunSummary s = run_pipeline(p, files, dry);
  EXPECT_EQ(statuses(s), (std::vector<FileStatus>{FileStatus::skipped, FileStatus::planned, FileStatus::skipped,
                                                  FileStatus::skipped}));
  EXPECT_EQ(dir.entries(), before) << "a dry run writes no file, no record";
  for (std::size_t i = 0; i < before.size(); ++i)
    EXPECT_EQ(fs::last_write_time(dir.path() / before[i]), times[i]) << before[i];
}

TEST_F(Batch, StartsNothingOnceInterrupted) {
  Pipeline p = pipeline();
  std::atomic<bool> interrupted{true};
  RunOptions o;
  o.interrupted = &interrupted;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  EXPECT_EQ(s.not_started, 4);
  EXPECT_EQ(s.ok, 0);
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

TEST_F(Batch, FinishesTheFileInFlightAndStartsNoOtherWhenInterrupted) {
  // The interrupt comes while c0 runs, from inside its `write` stage (a stage that sets the flag
  // stands in for the signal): c0 is finished and written, the others are not started.
  Pipeline p = pipeline();
  std::atomic<bool> interrupted{false};
  struct Interrupting final : Stage {
    std::atomic<bool>* flag;
    explicit Interrupting(std::atomic<bool>* f) : flag(f) {}
    Status run(Job&, RunContext&) const override {
      *flag = true;
      return Status::ok();
    }
  };
  p.stages.insert(p.stages.begin() + 1, StageInstance{"interrupting", std::make_unique<Interrupting>(&interrupted),
                                                      "test", {}, {}, {}});
  RunOptions o;
  o.jobs = 1;
  o.interrupted = &interrupted;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  EXPECT_EQ(statuses(s), (std::vector<FileStatus>{FileStatus::ok, FileStatus::not_started,
                                                  FileStatus::not_started, FileStatus::not_started}));
  ASSERT_EQ(s.files[0].stages.size(), 4u) << "every stage of the file in flight ran";
  EXPECT_TRUE(io::read_gltf(out(0)));
}

TEST_F(Batch, ReportsStatusErrorTimingsAndKeysAsJson) {
  corrupt(3);
  Pipeline p = pipeline("on_error: continue\n");
  RunOptions o;
  o.jobs = 1;
  RunSummary s = run_pipeline(p, plan(p, o), o);
  const std::string json = report_json(p, s);
  EXPECT_CONTAINS(json, "\"format\": \"skelpipe-run-report/1\"");
  EXPECT_CONTAINS(json, "\"status\": \"ok\"");
  EXPECT_CONTAINS(json, "\"status\": \"failed\"");
  EXPECT_CONTAINS(json, "\"error\": ");
  EXPECT_CONTAINS(json, "\"stage\": \"passthrough\"");
  EXPECT_CONTAINS(json, "\"keys_before\": ");
  EXPECT_CONTAINS(json, "\"keys_after\": ");
  EXPECT_CONTAINS(json, "\"bytes_written\": ");
  EXPECT_CONTAINS(json, "\"failed\": 1");
  EXPECT_CONTAINS(json, "\"total\": 4");
}

TEST(RunReport, NamesWhatAnIndexFigureIsAbout) {
  // A figure that is a node index carries the node's name beside it ("labels"), for people.
  Pipeline p;
  p.file = "p.yaml";
  RunSummary s;
  FileResult& r = s.files.emplace_back();
  r.input = "walk.glb";
  r.status = FileStatus::ok;
  StageTiming& t = r.stages.emplace_back();
  t.stage = "reduce";
  t.report.figures.push_back({"animations[0].worst_node", 17, "", "LeftFoot"});
  t.report.figures.push_back({"animations[0].max_error_m", 4e-5, "m", ""});
  auto doc = nlohmann::json::parse(report_json(p, s));
  const auto& stage = doc["files"][0]["stages"][0];
  EXPECT_EQ(stage["figures"]["animations[0].worst_node"], 17);
  EXPECT_EQ(stage["labels"]["animations[0].worst_node"], "LeftFoot");
  EXPECT_FALSE(stage["labels"].contains("animations[0].max_error_m"));
}

TEST(FileStatusNames, AreReadable) {
  EXPECT_EQ(to_string(FileStatus::ok), "ok");
  EXPECT_EQ(to_string(FileStatus::failed), "failed");
  EXPECT_EQ(to_string(FileStatus::skipped), "skipped");
  EXPECT_EQ(to_string(FileStatus::planned), "planned");
  EXPECT_EQ(to_string(FileStatus::not_started), "not started");
}

}  // namespace
}  // namespace skelpipe
