// Stage `report` (stages/report.h has the contract).
#include "skelpipe/stages/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <limits>
#include <map>
#include <mutex>

#include "skelpipe/io/atomic_file.h"
#include "skelpipe/io/mesh_reader.h"
#include "skelpipe/io/png.h"
#include "skelpipe/io/source_scene.h"
#include "skelpipe/mesh/posed_mesh.h"
#include "skelpipe/mesh/raster.h"
#include "skelpipe/mesh/vertex_error.h"
#include "skelpipe/sample/error_metric.h"
#include "skelpipe/stages/resample.h"
#include "skelpipe/stages/side_files.h"
#include "stages/report_html.h"

namespace skelpipe {
namespace {

namespace html = report_html;
using html::escape;
using html::number;

constexpr int kTileWidth = 150, kTileHeight = 220;
constexpr std::uint8_t kBefore[3] = {165, 165, 165}, kAfter[3] = {70, 130, 215};
// The index's owner in the run's claims: one file every job of the run rewrites.
constexpr const char* kIndexOwner = "(report index)";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Warnings a page lists (a broken file can have thousands of findings).
constexpr std::size_t kMaxWarningRows = 200;

// The times a chart samples: every key time of both versions and the midpoints, or
// kMaxChartTimes evenly spaced ones over the clip when there are more.
std::vector<double> chart_times(const Animation* before, const Animation& after) {
  std::vector<double> keys = after.key_times();
  if (before) {
    const std::vector<double> b = before->key_times();
    keys.insert(keys.end(), b.begin(), b.end());
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<double> out;
  if (keys.empty()) return out;
  if (2 * keys.size() - 1 > kMaxChartTimes) {
    const double end = keys.back();
    for (std::size_t i = 0; i < kMaxChartTimes; ++i)
      out.push_back(end * static_cast<double>(i) / static_cast<double>(kMaxChartTimes - 1));
    return out;
  }
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0) out.push_back(0.5 * (keys[i - 1] + keys[i]));
    out.push_back(keys[i]);
  }
  return out;
}

// What the index shows of one input.
struct IndexRow {
  std::filesystem::path page;
  std::string input;
  double vertex_error = kNaN, joint_error = kNaN;
  std::size_t warnings = 0, errors = 0;
};

// Each row of the index also rides in it as a comment line, so a later run can take it back in:
// <!-- skelpipe-index-row PAGE_HEX INPUT_HEX VERTEX JOINT WARNINGS ERRORS --> (paths hex-encoded,
// so no byte of a name can end the comment).
constexpr std::string_view kRowTag = "<!-- skelpipe-index-row ";

std::string hex(std::string_view text) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : text) out += {kDigits[c >> 4], kDigits[c & 15]};
  return out.empty() ? "-" : out;
}

std::optional<std::string> unhex(std::string_view text) {
  if (text == "-") return std::string();
  if (text.size() % 2) return std::nullopt;
  std::string out;
  auto digit = [](char c) { return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1; };
  for (std::size_t i = 0; i < text.size(); i += 2) {
    const int hi = digit(text[i]), lo = digit(text[i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.push_back(static_cast<char>(hi * 16 + lo));
  }
  return out;
}

std::string index_row_comment(const IndexRow& r) {
  char numbers[128];
  std::snprintf(numbers, sizeof numbers, "%.17g %.17g %zu %zu", r.vertex_error, r.joint_error, r.warnings, r.errors);
  return std::string(kRowTag) + hex(r.page.string()) + " " + hex(r.input) + " " + numbers + " -->\n";
}

// The rows an index file holds (none when there is no such file, or a line does not parse).
std::vector<IndexRow> read_index_rows(const std::filesystem::path& index) {
  std::vector<IndexRow> out;
  std::ifstream in(index);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(kRowTag, 0) != 0) continue;
    std::istringstream fields(line.substr(kRowTag.size()));
    std::string page, input, vertex, joint;
    IndexRow r;
    if (!(fields >> page >> input >> vertex >> joint >> r.warnings >> r.errors)) continue;
    auto p = unhex(page), i = unhex(input);
    if (!p || !i) continue;
    r.page = *p, r.input = *i;
    r.vertex_error = std::strtod(vertex.c_str(), nullptr);  // "nan" reads back as NaN
    r.joint_error = std::strtod(joint.c_str(), nullptr);
    out.push_back(std::move(r));
  }
  return out;
}

std::optional<double> figure_of(const StageReport& r, const std::string& name) {
  for (const Figure& f : r.figures)
    if (f.name == name) return f.value;
  return std::nullopt;
}

struct ClipPage {
  std::string html;
  double vertex_error = kNaN, joint_error = kNaN;
  std::optional<std::string> png;  // bytes of the contact sheet
};

// The contact sheet: `frames` columns; rows before-front, after-front, before-side, after-side.
Result<std::string> contact_sheet(const Scene& scene, MeshPoser& poser, const Animation* before,
                                  const Animation& after, int frames) {
  const double end = after.duration();
  std::vector<double> times;
  for (int i = 0; i < frames; ++i) times.push_back(frames > 1 ? end * i / (frames - 1) : 0);
  ClipFrames fb, fa;
  const ClipFrameParts parts{.world_matrices = true, .world_rotations = false};
  sample_clip(scene, before ? before : &after, times, poser.nodes(), fb, parts);
  sample_clip(scene, &after, times, poser.nodes(), fa, parts);
  std::vector<std::vector<Vec3>> pb(times.size()), pa(times.size());
  ViewBox box[2];
  bool empty[2] = {true, true};
  for (std::size_t f = 0; f < times.size(); ++f) {
    if (Status s = poser.pose(fb, f, pb[f]); !s) return s.error();
    if (Status s = poser.pose(fa, f, pa[f]); !s) return s.error();
    for (int v = 0; v < 2; ++v) {
      extend_view_box(static_cast<View>(v), pb[f], box[v], empty[v]);
      extend_view_box(static_cast<View>(v), pa[f], box[v], empty[v]);
    }
  }
  Image sheet(kTileWidth * frames, kTileHeight * 4, 255);
  for (std::size_t f = 0; f < times.size(); ++f)
    for (int v = 0; v < 2; ++v)
      for (int which = 0; which < 2; ++which) {
        Image tile(kTileWidth, kTileHeight, (2 * v + which) % 2 ? 246 : 252);
        draw_mesh(tile, static_cast<View>(v), box[v], which ? pa[f] : pb[f], poser.triangles(), which ? kAfter : kBefore);
        sheet.paste(tile, kTileWidth * static_cast<int>(f), kTileHeight * (2 * v + which));
      }
  return io::png_bytes(sheet);
}

std::string base64(std::string_view bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t a = static_cast<unsigned char>(bytes[i]);
    const std::uint32_t b = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const std::uint32_t c = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const std::uint32_t n = a << 16 | b << 8 | c;
    out.push_back(kDigits[n >> 18 & 63]);
    out.push_back(kDigits[n >> 12 & 63]);
    out.push_back(i + 1 < bytes.size() ? kDigits[n >> 6 & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kDigits[n & 63] : '=');
  }
  return out;
}

class ReportStage final : public Stage {
 public:
  ReportStage(ReportOptions options, std::shared_ptr<const Scene> before, std::string before_name)
      : options_(std::move(options)),
        before_(std::move(before)),
        reference_name_(before_ ? before_name : "the file as read"),
        reference_short_(before_ ? "before" : "as read") {}

  Status run(Job& job, RunContext& ctx) const override {
    const io::Asset& asset = *job.asset;
    const Scene& scene = asset.scene;
    const std::string file = job.input.string();
    auto source = before_ ? Result<Scene>(*before_) : io::source_scene(asset);
    if (!source) return source.error();
    auto meshes = io::read_skinned_meshes(asset);
    if (!meshes) {  // the page without the mesh's charts and pictures, and why
      ctx.report.warn("REPORT_NO_MESH", "", "the skinned meshes cannot be read: " + meshes.error().message());
      meshes = std::vector<SkinnedMesh>();
    }

    SideFiles files = SideFiles::from_job(job, ctx);
    auto page = files.plan(options_.output, {}, "report page");
    if (!page) return page.error().at("output").at(file);
    std::vector<std::filesystem::path> sheets(scene.animations.size());
    if (options_.frames > 0 && !meshes->empty())
      for (std::size_t a = 0; a < scene.animations.size(); ++a)
        sheets[a] = files.plan_beside(*page, page->stem().string() + "_" + file_name_part(scene.animations[a].name, a) + ".png",
                                      "contact sheet of animations[" + std::to_string(a) + "]");
    std::optional<std::filesystem::path> index;
    if (!options_.index.empty()) {
      SideFiles at_index = SideFiles::from_job(job, ctx);
      auto p = at_index.plan(options_.index, {}, "report index");
      if (!p) return p.error().at("index").at(file);
      if (Status s = at_index.check(nullptr); !s) return s.error().at("index").at(file);
      index = *p;
    }
    if (Status s = files.check(ctx.claims); !s) return s.error().at("output").at(file);
    if (index && ctx.claims)
      if (Status s = ctx.claims->claim(kIndexOwner, std::vector<NamedFile>{{*index, "report index"}}); !s)
        return s.error().at("index").at(file);

    MeshPoser poser(scene, std::move(*meshes), SkinningMethod::lbs);
    IndexRow row{*page, file};
    std::string body;
    for (std::size_t a = 0; a < scene.animations.size(); ++a) {
      auto clip = clip_section(job, *source, poser, a, sheets[a], files);
      if (!clip) return clip.error().at("animations[" + std::to_string(a) + "]").at(file);
      body += clip->html;
      auto worst = [](double x, double y) { return std::isnan(x) ? y : std::isnan(y) ? x : std::max(x, y); };
      row.vertex_error = worst(row.vertex_error, clip->vertex_error);
      row.joint_error = worst(row.joint_error, clip->joint_error);
    }
    body += stage_sections(job, row);

    std::string page_html = html::page_begin(job.input.filename().string() + " - skelpipe report");
    page_html += "<h1>" + escape(job.input.filename().string()) + "</h1><p class=\"muted\">" + escape(file) +
                 (job.output.empty() ? "" : " &rarr; " + escape(job.output.string())) + "</p>";
    page_html += summary_table(job, row);
    page_html += body + html::page_end();
    files.add(*page, std::move(page_html));
    if (Status w = files.write(ctx.report); !w) return w.error().at(file);
    ctx.report.figures.push_back({"pages_written", 1, "", page->string()});
    if (!std::isnan(row.vertex_error)) ctx.report.figures.push_back({"vertex_error_max_m", row.vertex_error, "m"});
    if (!std::isnan(row.joint_error)) ctx.report.figures.push_back({"joint_error_max_m", row.joint_error, "m"});
    if (index)
      if (Status s = write_index(*index, row); !s) return s.error().at("index").at(file);
    return Status::ok();
  }

 private:
  // One animation's section: keys per stage, error charts, stage curves, the contact sheet.
  Result<ClipPage> clip_section(const Job& job, const Scene& source, MeshPoser& poser, std::size_t a,
                                const std::filesystem::path& sheet, SideFiles& files) const {
    const Scene& scene = job.asset->scene;
    const Animation& after = scene.animations[a];
    const Animation* before = nullptr;
    for (const Animation& s : source.animations)
      if (after.source_index >= 0 && s.source_index == after.source_index) before = &s;
    ClipPage out;
    const std::string at = "animations[" + std::to_string(a) + "]";
    std::string& h = out.html;
    h += "<h2>" + escape(at) + " &ldquo;" + escape(after.name) + "&rdquo;</h2>";
    h += "<p>" + number(after.duration()) + " s";
    if (!before) h += " &middot; <span class=\"muted\">new: nothing to compare against</span>";
    h += "</p>";
    // Keys: as read, after each stage that says, now.
    h += "<table><tr><th>keys</th>";
    std::string values;
    if (before) {
      h += "<th>" + escape(reference_short_) + "</th>";
      values += "<td class=\"n\">" + std::to_string(count_keys(*before).total()) + "</td>";
    }
    for (const StageRecord& r : job.done)
      if (auto k = figure_of(r.report, at + ".keys_after")) {
        h += "<th>after " + escape(r.stage) + "</th>";
        values += "<td class=\"n\">" + number(*k) + "</td>";
      }
    h += "<th>now</th></tr><tr><td></td>" + values + "<td class=\"n\">" + std::to_string(count_keys(after).total()) +
         "</td></tr></table>";
    if (before) {
      const std::vector<double> times = chart_times(before, after);
      // The nodes either version moves (a stage may have dropped a channel).
      std::vector<NodeId> nodes = moved_nodes(scene, after), also = moved_nodes(scene, *before);
      nodes.insert(nodes.end(), also.begin(), also.end());
      std::sort(nodes.begin(), nodes.end());
      nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
      WorldErrorMeter meter(scene, *before, after, std::move(nodes), kDefaultShellM);
      html::Curve joint{"joint error (max)", "#d62728", times, {}};
      for (double t : times) joint.y.push_back(meter.at(t).max_m);
      out.joint_error = joint.y.empty() ? 0 : *std::max_element(joint.y.begin(), joint.y.end());
      std::vector<html::Curve> curves{joint};
      if (poser.vertex_count() > 0) {
        auto v = measure_vertex_error(poser, before, &after, times);
        if (!v) return v.error();
        curves.push_back({"skinned vertex error (max)", "#1f77b4", times, v->time_max_m});
        out.vertex_error = v->max_m;
      }
      h += "<p>Largest joint error " + number(out.joint_error) + " m";
      if (!std::isnan(out.vertex_error)) h += ", largest skinned-vertex error " + number(out.vertex_error) + " m";
      h += " (now against " + escape(reference_name_) + ").</p>";
      h += html::svg_chart("error against " + reference_name_, "m", curves);
    }
    // Curves the stages recorded for this animation, one chart per stage, chart name and unit
    // ("ik: foot height", m), in the order the stage recorded them.
    static constexpr const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"};
    for (const StageRecord& r : job.done) {
      std::vector<std::pair<std::pair<std::string, std::string>, std::vector<html::Curve>>> charts;
      for (const Series& s : r.report.series)
        if (s.name.rfind(at + ".", 0) == 0) {
          const std::pair<std::string, std::string> key{s.chart.empty() ? r.stage : r.stage + ": " + s.chart, s.unit};
          auto it = std::find_if(charts.begin(), charts.end(), [&](const auto& c) { return c.first == key; });
          if (it == charts.end()) it = charts.insert(charts.end(), {key, {}});
          it->second.push_back({s.label, kColours[it->second.size() % 6], s.t, s.y,
                                s.label.find("before") != std::string::npos});
        }
      for (const auto& [key, curves] : charts) h += html::svg_chart(key.first, key.second, curves);
    }
    if (!sheet.empty()) {
      auto png = contact_sheet(scene, poser, before, after, options_.frames);
      if (!png) return png.error().at("contact sheet");
      h += "<h3>Contact sheet</h3><p class=\"muted\">" + std::to_string(options_.frames) +
           " evenly spaced times from 0 to " + number(after.duration()) +
           " s; rows: front before (grey), front after (blue), side before, side after.</p>";
      h += "<img class=\"sheet\" alt=\"contact sheet of " + escape(after.name) + "\" src=\"data:image/png;base64," +
           base64(*png) + "\">";
      files.add(sheet, std::move(*png));
    }
    return out;
  }

  // Warnings and findings of every stage, then every stage's figures.
  std::string stage_sections(const Job& job, IndexRow& row) const {
    std::string h = "<h2>Warnings and findings</h2>";
    std::string rows;
    std::size_t shown = 0;
    for (const StageRecord& r : job.done)
      for (const StageWarning& w : r.report.warnings) {
        ++row.warnings;
        if (w.severity == Severity::error) ++row.errors;
        if (++shown > kMaxWarningRows) continue;
        const char* cls = w.severity == Severity::error ? "bad" : w.severity == Severity::warning ? "warn" : "muted";
        rows += "<tr><td>" + escape(r.stage) + "</td><td class=\"" + cls + "\">" + escape(to_string(w.severity)) +
                "</td><td>" + escape(w.code) + "</td><td>" + escape(w.path) + "</td><td class=\"n\">" +
                (w.time_s ? number(*w.time_s) + " s" : "") + "</td><td>" + escape(w.message) + "</td></tr>";
      }
    h += rows.empty() ? "<p class=\"ok\">None.</p>"
                      : "<table><tr><th>stage</th><th>severity</th><th>code</th><th>glTF path</th><th>time</th>"
                        "<th>message</th></tr>" + rows + "</table>";
    if (shown > kMaxWarningRows)
      h += "<p class=\"muted\">and " + std::to_string(shown - kMaxWarningRows) +
           " more (every one is in the run report, `skelpipe run --report`).</p>";
    h += "<h2>Stages</h2>";
    for (const StageRecord& r : job.done) {
      h += "<details><summary>" + escape(r.stage) + " &middot; " + number(r.seconds) + " s &middot; " +
           std::to_string(r.report.figures.size()) + " figures</summary><table>";
      for (const Figure& f : r.report.figures)
        h += "<tr><td>" + escape(f.name) + "</td><td class=\"n\">" + number(f.value) + "</td><td>" + escape(f.unit) +
             "</td><td>" + escape(f.label) + "</td></tr>";
      h += "</table></details>";
    }
    return h;
  }

  std::string summary_table(const Job& job, const IndexRow& row) const {
    std::string h = "<table><tr><th>stages</th><td>";
    for (const StageRecord& r : job.done) h += escape(r.stage) + " &rarr; ";
    h += "report</td></tr><tr><th>compared against</th><td>" + escape(reference_name_) + "</td></tr>";
    auto line = [&](const char* name, double v) {
      h += std::string("<tr><th>") + name + "</th><td>" + (std::isnan(v) ? "&ndash;" : number(v) + " m") + "</td></tr>";
    };
    line("largest skinned-vertex error", row.vertex_error);
    line("largest joint error", row.joint_error);
    return h + "<tr><th>warnings</th><td>" + std::to_string(row.warnings) + " (" + std::to_string(row.errors) +
           " errors)</td></tr></table>";
  }

  // Adds `row` to the run's index and writes it again, worst first. The first time in a run, the
  // rows of the index an earlier run wrote are taken in (those whose page still exists): an input
  // skipped as up to date keeps its row.
  Status write_index(const std::filesystem::path& index, const IndexRow& row) const {
    std::lock_guard<std::mutex> lock(index_mutex_);
    if (!index_read_) {
      index_read_ = true;
      for (IndexRow& r : read_index_rows(index)) {
        std::error_code ec;
        if (std::filesystem::exists(r.page, ec)) rows_.emplace(r.input, std::move(r));
      }
    }
    rows_[row.input] = row;
    std::vector<const IndexRow*> order;
    for (const auto& [input, r] : rows_) order.push_back(&r);
    auto key = [](double v) { return std::isnan(v) ? -1.0 : v; };
    std::stable_sort(order.begin(), order.end(), [&](const IndexRow* x, const IndexRow* y) {
      if (key(x->vertex_error) != key(y->vertex_error)) return key(x->vertex_error) > key(y->vertex_error);
      if (key(x->joint_error) != key(y->joint_error)) return key(x->joint_error) > key(y->joint_error);
      return x->warnings > y->warnings;
    });
    std::string h = html::page_begin("skelpipe report index");
    h += "<h1>skelpipe report</h1><p class=\"muted\">" + std::to_string(order.size()) +
         " inputs, worst first</p><table><tr><th>input</th><th>skinned-vertex error (m)</th>"
         "<th>joint error (m)</th><th>warnings</th><th>errors</th></tr>";
    const std::filesystem::path dir = std::filesystem::absolute(index).parent_path();
    for (const IndexRow* r : order) {
      const std::string link = std::filesystem::absolute(r->page).lexically_relative(dir).generic_string();
      auto cell = [](double v) { return std::isnan(v) ? std::string("&ndash;") : number(v); };
      h += "<tr><td><a href=\"" + escape(link) + "\">" + escape(r->input) + "</a></td><td class=\"n\">" +
           cell(r->vertex_error) + "</td><td class=\"n\">" + cell(r->joint_error) + "</td><td class=\"n\">" +
           std::to_string(r->warnings) + "</td><td class=\"n" + (r->errors ? " bad" : "") + "\">" +
           std::to_string(r->errors) + "</td></tr>";
    }
    h += "</table>\n";
    for (const IndexRow* r : order) h += index_row_comment(*r);
    h += html::page_end();
    std::error_code ec;
    std::filesystem::create_directories(index.parent_path(), ec);
    return io::write_file_atomic(index, std::span<const char>(h.data(), h.size()));
  }

  ReportOptions options_;
  std::shared_ptr<const Scene> before_;
  std::string reference_name_, reference_short_;  // what the page compares against, for people
  mutable std::mutex index_mutex_;
  mutable bool index_read_ = false;
  mutable std::map<std::string, IndexRow> rows_;  // by input, for the index
};

}  // namespace

Result<ReportOptions> read_report_options(OptionReader& in) {
  ReportOptions o;
  in.read("output", o.output, {.doc = "page template (.html), as the pipeline's `output` plus {output_dir} (the glTF output's folder)"});
  in.read("index", o.index, {.doc = "index page of the run (.html), listing every input worst first; empty: none"});
  in.read("frames", o.frames, {.doc = "times in each contact sheet (0: no pictures)", .min = 0, .max = 24});
  if (Status s = in.finish(); !s) return s.error();
  if (Status s = check_side_file_template(o.output); !s) return in.error("output", s.error().message());
  if (!o.output.ends_with(".html")) return in.error("output", "must end in .html, got \"" + o.output + "\"");
  if (!has_placeholder(o.output, "stem") && !has_placeholder(o.output, "name"))
    return in.error("output", "must name the input ({stem} or {name}), so that the inputs of a batch never share "
                              "a page; got \"" + o.output + "\"");
  if (!o.index.empty()) {
    if (Status s = check_file_template(o.index); !s) return in.error("index", s.error().message());
    if (!o.index.ends_with(".html")) return in.error("index", "must end in .html, got \"" + o.index + "\"");
    for (std::string_view k : {"stem", "name", "ext", "dir"})
      if (has_placeholder(o.index, k))
        return in.error("index", "is one file for the whole run: it cannot name the input ({" + std::string(k) +
                                     "}); got \"" + o.index + "\"");
  }
  return o;
}

std::unique_ptr<Stage> make_report_stage(ReportOptions options, std::shared_ptr<const Scene> before,
                                         std::string before_name) {
  return std::make_unique<ReportStage>(std::move(options), std::move(before), std::move(before_name));
}

StageInfo report_stage_info() {
  return {"report",
          "Write an HTML page per input (error charts, contact sheets, warnings, every stage's figures) and an "
          "index of the run, worst first. The scene is not changed.",
          [](OptionReader& in) -> Result<std::unique_ptr<Stage>> {
            auto o = read_report_options(in);
            if (!o) return o.error();
            return make_report_stage(std::move(*o));
          }};
}

}  // namespace skelpipe
