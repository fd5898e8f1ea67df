// Stage `resample` and the clip helpers it shares with `reduce`.
#include "skelpipe/stages/resample.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "skelpipe/model/hierarchy.h"
#include "skelpipe/model/written_keys.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/vertex_error_report.h"
#include "skelpipe/sample/sampler.h"

namespace skelpipe {

PathKeyCounts count_keys(const Animation& animation) {
  PathKeyCounts counts;
  const std::vector<std::optional<Path>> paths = sampler_paths(animation);
  for (std::size_t k = 0; k < animation.samplers.size(); ++k)
    if (paths[k]) counts[*paths[k]] += animation.samplers[k].key_count();
  return counts;
}

std::vector<std::optional<Path>> sampler_paths(const Animation& animation) {
  std::vector<std::optional<Path>> paths(animation.samplers.size());
  for (const Channel& c : animation.channels) {
    const auto k = static_cast<std::size_t>(c.sampler);
    if (k < paths.size() && !paths[k]) paths[k] = c.path;
  }
  return paths;
}

Result<std::vector<std::size_t>> select_animations(const Scene& scene,
                                                   std::span<const std::string> selectors) {
  std::vector<std::size_t> out;
  if (selectors.empty()) {
    for (std::size_t i = 0; i < scene.animations.size(); ++i) out.push_back(i);
    return out;
  }
  for (const std::string& sel : selectors) {
    bool found = false;
    for (std::size_t i = 0; i < scene.animations.size(); ++i)
      if (scene.animations[i].name == sel) {
        out.push_back(i);
        found = true;
      }
    std::size_t index = 0;
    auto r = std::from_chars(sel.data(), sel.data() + sel.size(), index);
    if (!found && r.ec == std::errc() && r.ptr == sel.data() + sel.size() &&
        index < scene.animations.size()) {
      out.push_back(index);
      found = true;
    }
    if (!found) {
      std::string list;
      for (std::size_t i = 0; i < scene.animations.size(); ++i)
        list += (i ? ", " : "") + std::to_string(i) + " \"" + scene.animations[i].name + "\"";
      return fail("animations: no animation \"", sel, "\" (by name or index); the file has ",
                  scene.animations.empty() ? std::string("none") : list);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

namespace {

}  // namespace

Result<std::vector<double>> resample_times(const Animation& clip, const ResampleOptions& o) {
  if (!std::isfinite(o.start_s)) return fail("start: must be a finite time, got ", o.start_s, " s");
  if (std::isnan(o.end_s)) return fail("end: must be a time, got ", o.end_s);
  const double clip_end = clip.end_time();
  const double end = std::min(o.end_s, clip_end);
  // glTF key times are >= 0; a file with earlier keys (invalid, but readable) starts there.
  const double start = o.start_s > 0 ? o.start_s : std::min(0.0, clip.start_time());
  if (start > end)
    return fail("start ", o.start_s, " s is after the clip's last key (", end, " s)");
  std::vector<double> times;
  if (o.times.empty()) {
    if (!(o.fps > 0)) return fail("fps must be > 0, got ", o.fps);
    // i / fps from `start`, computed from i (no accumulated rounding), then the exact end. A grid
    // time within a thousandth of a frame of the end is the end: float key times rarely land
    // exactly on i / fps, and a near-duplicate key would only cost space.
    if (!std::isfinite(o.fps)) return fail("fps: must be a finite rate, got ", o.fps);
    const double span = end - start;
    // Bounded before anything is allocated: a rate far beyond any use on a long clip would ask
    // for more memory than the machine has.
    const double count = std::floor(span * o.fps) + 2;
    if (!(count <= kMaxResampleTimes))
      return fail("fps: ", o.fps, " Hz over ", span, " s would make ", count,
                  " key times per channel; at most ", kMaxResampleTimes, " are allowed");
    const auto frames = static_cast<std::size_t>(count - 2);
    times.reserve(frames + 2);
    for (std::size_t i = 0; i <= frames; ++i) times.push_back(start + static_cast<double>(i) / o.fps);
    const double on_grid = 1e-3 / o.fps;
    if (end - times.back() <= on_grid) times.back() = end;
    else times.push_back(end);
  } else {
    for (double t : o.times)
      if (t >= start && t < end) times.push_back(t);
    times.push_back(end);
  }
  // Rounded to float32 as they will be stored; at rates far beyond any use two neighbours could
  // round to one float, and key times must strictly increase.
  for (double& t : times) t = as_float(t);
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

namespace {

// resample_clip(), optionally consuming the clip: with `consume` (the clip itself, which the
// caller replaces by the result), each input sampler is freed as soon as its output exists, so
// that the output is built in the memory the input gives back instead of fresh memory. On the
// 1.4M-key stress clip that is 13 MB less to page-fault in, the input (40 MB) being freed a
// sampler at a time. Nothing is consumed before the last possible error.
Result<ResampleResult> resample(const Scene& scene, const Animation& clip,
                                const ResampleOptions& options, Animation* consume) {
  SKELPIPE_ASSERT(!consume || consume == &clip, "only the clip itself can be consumed");
  if (options.measure_error) consume = nullptr;  // the measurement needs the input
  auto times = resample_times(clip, options);
  if (!times) return times.error();
  ResampleResult result;
  result.times = times->size();
  result.keys_before = count_keys(clip);
  // The output is built sampler by sampler: copying the whole input clip first would copy every
  // key only to overwrite it (a quarter of the run time on a 1.4M-key clip).
  Animation& out = result.animation;
  out.name = clip.name;
  out.channels = clip.channels;
  out.source_index = clip.source_index;
  out.samplers.resize(clip.samplers.size());

  std::vector<bool> rotation(clip.samplers.size(), false), wanted(clip.samplers.size(), false);
  std::vector<bool> joint(scene.nodes.size(), false);
  for (NodeId j : joint_nodes(scene)) joint[static_cast<std::size_t>(j.value)] = true;
  for (const Channel& c : clip.channels) {
    const auto k = static_cast<std::size_t>(c.sampler);
    if (c.path == Path::rotation) rotation[k] = true;
    const auto n = static_cast<std::size_t>(c.node.value);
    if (!options.skins_only || (n < joint.size() && joint[n])) wanted[k] = true;
  }

  const std::size_t count = times->size();
  double values = 0;
  for (std::size_t k = 0; k < clip.samplers.size(); ++k)
    if (wanted[k] && clip.samplers[k].key_count() > 1)
      values += static_cast<double>(count) * clip.samplers[k].components;
  if (values > kMaxResampleValues)
    return fail(options.times.empty() ? "fps: " : "times: ", count, " key times x the clip's ",
                "channels would make ", values, " values; at most ", kMaxResampleValues,
                " are allowed");
  const double first = times->front(), last = times->back();
  const KeyTimes grid(std::move(*times));  // one array for every resampled sampler
  for (std::size_t k = 0; k < clip.samplers.size(); ++k) {
    const Sampler& in = clip.samplers[k];
    if (!wanted[k] || in.key_count() <= 1) {
      // A one-key sampler is constant: resampling would only repeat its value. When a trimmed
      // range leaves its key outside, the key moves inside, so the clip's range is the output's.
      out.samplers[k] = consume ? std::move(consume->samplers[k]) : in;
      if (wanted[k] && out.samplers[k].key_count() == 1)
        out.samplers[k].times.set(0, std::clamp(out.samplers[k].times[0], first, last));
      ++result.samplers_kept;
      continue;
    }
    ++result.samplers_resampled;
    Sampler s;
    s.components = in.components;
    s.interpolation = options.interpolation == ResampleInterpolation::keep &&
                              in.interpolation == Interpolation::step
                          ? Interpolation::step
                          : Interpolation::linear;
    s.times = grid;
    const auto c = static_cast<std::size_t>(in.components);
    s.values.resize(count * c);
    std::size_t hint = 0;
    for (std::size_t i = 0; i < count; ++i) {
      double* v = s.values.data() + i * c;
      // Output times increase: walk the hint forward so that find_key() hits it instead of
      // bisecting (downsampling skips several keys per output key).
      while (hint + 1 < in.key_count() && in.times[hint + 1] <= s.times[i]) ++hint;
      evaluate(in, rotation[k], s.times[i], std::span<double>(v, c), &hint);
    }
    // Neighbouring rotation keys in one hemisphere, so that slerp between them (here and in every
    // engine) takes the short arc, which is the arc evaluate() took; float32 as written.
    finish_keys(s.values, c, rotation[k]);
    out.samplers[k] = std::move(s);
    if (consume) consume->samplers[k] = Sampler{};
  }
  result.keys_after = count_keys(out);
  if (options.measure_error) {
    const std::vector<double>& grid_times = grid;
    const std::vector<double> at = error_times(clip, grid_times);
    result.error = measure_clip_error(scene, clip, out, at, options.shell_m);
    result.max_weight_error = max_weight_error(clip, out, at);
  }
  return result;
}

}  // namespace

Result<ResampleResult> resample_clip(const Scene& scene, const Animation& clip,
                                     const ResampleOptions& options) {
  return resample(scene, clip, options, nullptr);
}

namespace {

class ResampleStage final : public Stage {
 public:
  ResampleStage(ResampleOptions options, std::vector<std::string> animations)
      : options_(std::move(options)), animations_(std::move(animations)) {}

  Status run(Job& job, RunContext& ctx) const override {
    if (!job.asset) return fail("resample: no scene loaded (the pipeline must start with load)");
    Scene& scene = job.asset->scene;
    auto selected = select_animations(scene, animations_);
    if (!selected) return selected.error().at(job.input.string());
    const VertexErrorProbe probe = VertexErrorProbe::before(*job.asset, *selected, ctx.report);
    PathKeyCounts before, after;
    std::size_t resampled = 0;
    for (std::size_t i : *selected) {
      Animation& a = scene.animations[i];
      if (a.channels.empty()) continue;  // only channels skelpipe passes through untouched
      auto r = resample(scene, a, options_, &a);  // `a` is replaced by the result below
      if (!r)
        return r.error().at(job.input.string() + ": animations[" + std::to_string(i) + "] \"" +
                            a.name + "\"");
      for (Path p : {Path::translation, Path::rotation, Path::scale, Path::weights}) {
        before[p] += r->keys_before[p];
        after[p] += r->keys_after[p];
      }
      const std::string at = "animations[" + std::to_string(i) + "].";
      ctx.report.figures.push_back({at + "keys_before", static_cast<double>(r->keys_before.total()), ""});
      ctx.report.figures.push_back({at + "keys_after", static_cast<double>(r->keys_after.total()), ""});
      ctx.report.figures.push_back({at + "times", static_cast<double>(r->times), ""});
      if (r->error) {
        ctx.report.figures.push_back({at + "max_error_m", r->error->max_m, "m"});
        ctx.report.figures.push_back({at + "mean_error_m", r->error->mean_m, "m"});
        ctx.report.figures.push_back({at + "worst_node", static_cast<double>(r->error->worst_node.value), "",
                                      report_node_name(scene, r->error->worst_node)});
        ctx.report.figures.push_back({at + "worst_time_s", r->error->worst_time_s, "s"});
        if (r->keys_before[Path::weights] > 0)
          ctx.report.figures.push_back({at + "max_weight_error", r->max_weight_error, ""});
      }
      a = std::move(r->animation);
      ++resampled;
    }
    ctx.report.figures.push_back({"animations_resampled", static_cast<double>(resampled), ""});
    for (Path p : {Path::translation, Path::rotation, Path::scale, Path::weights}) {
      const std::string name(to_string(p));
      ctx.report.figures.push_back({name + ".keys_before", static_cast<double>(before[p]), ""});
      ctx.report.figures.push_back({name + ".keys_after", static_cast<double>(after[p]), ""});
    }
    ctx.report.figures.push_back({"keys_before", static_cast<double>(before.total()), ""});
    ctx.report.figures.push_back({"keys_after", static_cast<double>(after.total()), ""});
    if (Status s = probe.report(*job.asset, ctx.report); !s) return s.error().at(job.input.string());
    return Status::ok();
  }

 private:
  ResampleOptions options_;
  std::vector<std::string> animations_;
};

}  // namespace

StageInfo resample_stage_info() {
  return {"resample",
          "Resample clips onto a uniform time grid (or given times): exact values, LINEAR output, "
          "short-arc rotations, the clip's end kept.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            ResampleOptions o;
            std::string interpolation = "linear";
            std::vector<std::string> animations;
            in.read("fps", o.fps, {.doc = "output rate: keys at start + i / fps, plus the clip's end",
                                   .unit = "Hz", .min = 0, .max = 10000, .min_exclusive = true});
            in.read("times", o.times, {.doc = "explicit output times instead of the fps grid "
                                              "(the clip's end is always added)",
                                       .unit = "s", .min = 0});
            in.read("start", o.start_s, {.doc = "first output time; earlier keys are dropped",
                                         .unit = "s", .min = 0});
            in.read("end", o.end_s, {.doc = "last output time (by default the clip's last key); later "
                                            "keys are dropped",
                                     .unit = "s", .min = 0});
            in.read("interpolation", interpolation,
                    {.doc = "output interpolation: linear, or keep (STEP channels stay STEP)",
                     .choices = {"linear", "keep"}});
            in.read("animations", animations,
                    {.doc = "animations to resample, by name or index (default: all)"});
            in.read("skins_only", o.skins_only,
                    {.doc = "leave channels on nodes that are no skin's joint (props, morph "
                            "weights) as they are"});
            in.read("measure_error", o.measure_error,
                    {.doc = "measure the output's world-space error against the input over the "
                            "whole clip (as reduce does) and report it"});
            in.read("shell_m", o.shell_m,
                    {.doc = "with measure_error: distance of the virtual points along each "
                            "joint's local axes", .unit = "m", .min = 0});
            if (Status s = in.finish(); !s) return s.error();
            if (in.given("fps") && in.given("times"))
              return in.error("times", "give either fps or times, not both");
            for (std::size_t i = 1; i < o.times.size(); ++i)
              if (!(o.times[i] > o.times[i - 1]))
                return in.error("times", fail("must strictly increase; ", o.times[i], " follows ",
                                              o.times[i - 1]).message());
            if (in.given("end") && !(o.end_s >= o.start_s))
              return in.error("end", fail("must be >= start (", o.start_s, " s), got ", o.end_s).message());
            o.interpolation = interpolation == "keep" ? ResampleInterpolation::keep
                                                      : ResampleInterpolation::linear;
            return std::unique_ptr<Stage>(std::make_unique<ResampleStage>(o, animations));
          }};
}

}  // namespace skelpipe
