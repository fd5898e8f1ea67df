// OptionReader over a MapOptionSource: one declaration parses, defaults, validates and documents an
// option. Each test breaks exactly one rule (STYLE.md, section 7).
#include "skelpipe/stages/option_reader.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace skelpipe {
namespace {

using Pairs = std::vector<std::pair<std::string, std::string>>;

// The options of an imaginary stage, read the way a real stage reads them.
struct Options {
  bool loop = false;
  int passes = 2;
  double fps = 30;
  double tolerance = 0.001;
  std::string mode = "linear";
  std::string label;
  std::vector<double> weights = {1, 2};
  std::vector<std::string> joints;
};

void declare(OptionReader& in, Options& o) {
  in.read("loop", o.loop, {.doc = "treat the clip as a loop"});
  in.read("passes", o.passes, {.doc = "smoothing passes", .min = 0, .max = 10});
  in.read("fps", o.fps, {.doc = "output rate", .unit = "Hz", .min = 0, .min_exclusive = true});
  in.read("tolerance", o.tolerance, {.doc = "allowed error", .unit = "m", .min = 0});
  in.read("mode", o.mode, {.doc = "interpolation", .choices = {"linear", "step", "cubic"}});
  in.read("label", o.label, {.doc = "a free text"});
  in.read("weights", o.weights, {.doc = "per-axis weights", .min = 0});
  in.read("joints", o.joints, {.doc = "joints to keep"});
}

struct Outcome {
  Options options;
  Status status;
};

Outcome read_all(Pairs values) {
  MapOptionSource source(std::move(values), "test.yaml:3:5");
  OptionReader in(&source, "imaginary");
  Outcome out;
  declare(in, out.options);
  out.status = in.finish();
  return out;
}

std::string message(const Status& s) { return s ? std::string("<ok>") : s.error().message(); }

TEST(OptionReader, KeepsEveryDefaultWhenNothingIsGiven) {
  Outcome r = read_all({});
  ASSERT_TRUE(r.status) << message(r.status);
  const Options d;
  EXPECT_EQ(r.options.loop, d.loop);
  EXPECT_EQ(r.options.passes, d.passes);
  EXPECT_EQ(r.options.fps, d.fps);
  EXPECT_EQ(r.options.tolerance, d.tolerance);
  EXPECT_EQ(r.options.mode, d.mode);
  EXPECT_EQ(r.options.label, d.label);
  EXPECT_EQ(r.options.weights, d.weights);
  EXPECT_EQ(r.options.joints, d.joints);
}

TEST(OptionReader, ReadsEveryType) {
  Outcome r = read_all({{"loop", "true"},
                        {"passes", "7"},
                        {"fps", "24.5"},
                        {"tolerance", "1e-4"},
                        {"mode", "step"},
                        {"label", "hello world"},
                        {"weights", "[0.5, 3]"},
                        {"joints", "hips,spine"}});
  ASSERT_TRUE(r.status) << message(r.status);
  EXPECT_TRUE(r.options.loop);
  EXPECT_EQ(r.options.passes, 7);
  EXPECT_DOUBLE_EQ(r.options.fps, 24.5);
  EXPECT_DOUBLE_EQ(r.options.tolerance, 1e-4);
  EXPECT_EQ(r.options.mode, "step");
  EXPECT_EQ(r.options.label, "hello world");
  EXPECT_EQ(r.options.weights, (std::vector<double>{0.5, 3}));
  EXPECT_EQ(r.options.joints, (std::vector<std::string>{"hips", "spine"}));
}

TEST(OptionReader, ReadsTheYamlSpellingsOfBooleans) {
  for (const char* yes : {"true", "yes", "on"}) {
    Outcome r = read_all({{"loop", yes}});
    ASSERT_TRUE(r.status) << yes << ": " << message(r.status);
    EXPECT_TRUE(r.options.loop) << yes;
  }
  for (const char* no : {"false", "no", "off"}) {
    Options o;
    o.loop = true;
    MapOptionSource source({{"loop", no}}, "here");
    OptionReader in(&source, "imaginary");
    in.read("loop", o.loop, {.doc = "d"});
    ASSERT_TRUE(in.finish()) << no;
    EXPECT_FALSE(o.loop) << no;
  }
}

TEST(OptionReader, ReadsASingleScalarAsAOneElementList) {
  Outcome r = read_all({{"weights", "4"}, {"joints", "hips"}});
  ASSERT_TRUE(r.status) << message(r.status);
  EXPECT_EQ(r.options.weights, (std::vector<double>{4}));
  EXPECT_EQ(r.options.joints, (std::vector<std::string>{"hips"}));
}

TEST(OptionReader, ReadsAnEmptyList) {
  Outcome r = read_all({{"weights", "[]"}});
  ASSERT_TRUE(r.status) << message(r.status);
  EXPECT_TRUE(r.options.weights.empty());
}

TEST(OptionReader, RejectsAStringWhereANumberIsExpected) {
  Outcome r = read_all({{"fps", "thirty"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("option 'fps'"), std::string::npos) << message(r.status);
  EXPECT_NE(message(r.status).find("expected a number"), std::string::npos) << message(r.status);
  EXPECT_NE(message(r.status).find("\"thirty\""), std::string::npos) << message(r.status);
  EXPECT_NE(message(r.status).find("stage 'imaginary'"), std::string::npos) << message(r.status);
  EXPECT_EQ(message(r.status).rfind("test.yaml:3:5", 0), 0u) << message(r.status);
}

TEST(OptionReader, RejectsAFractionWhereAnIntegerIsExpected) {
  Outcome r = read_all({{"passes", "2.5"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("expected an integer"), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsAWordWhereABooleanIsExpected) {
  Outcome r = read_all({{"loop", "maybe"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("expected true or false"), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsNonFiniteNumbers) {
  for (const char* text : {"inf", "nan", "1e999"}) {
    Outcome r = read_all({{"fps", text}});
    EXPECT_FALSE(r.status) << text;
  }
}

TEST(OptionReader, RejectsAListWhereAScalarIsExpected) {
  Outcome r = read_all({{"fps", "[1, 2]"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("expected a number"), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsANonNumberInsideAListOfNumbers) {
  Outcome r = read_all({{"weights", "[1, x]"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("item 2: expected a number, got \"x\""), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsTheExclusiveMinimumItself) {
  Outcome r = read_all({{"fps", "0"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("must be > 0, got 0"), std::string::npos) << message(r.status);
}

TEST(OptionReader, AcceptsJustAboveTheExclusiveMinimum) {
  Outcome r = read_all({{"fps", "1e-9"}});
  ASSERT_TRUE(r.status) << message(r.status);
  EXPECT_DOUBLE_EQ(r.options.fps, 1e-9);
}

TEST(OptionReader, AcceptsTheInclusiveMinimumItself) {
  Outcome r = read_all({{"tolerance", "0"}});
  ASSERT_TRUE(r.status) << message(r.status);
  EXPECT_EQ(r.options.tolerance, 0);
}

TEST(OptionReader, RejectsBelowTheInclusiveMinimum) {
  Outcome r = read_all({{"tolerance", "-0.5"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("must be >= 0, got -0.5"), std::string::npos) << message(r.status);
}

TEST(OptionReader, AcceptsBothEndsOfAClosedRange) {
  for (const char* text : {"0", "10"}) {
    Outcome r = read_all({{"passes", text}});
    EXPECT_TRUE(r.status) << text << ": " << message(r.status);
  }
}

TEST(OptionReader, RejectsAboveTheMaximum) {
  Outcome r = read_all({{"passes", "11"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("must be >= 0, <= 10, got 11"), std::string::npos)
      << message(r.status);
}

TEST(OptionReader, ChecksTheRangeOfEveryListItem) {
  Outcome r = read_all({{"weights", "[1, -2]"}});
  ASSERT_FALSE(r.status);
  EXPECT_NE(message(r.status).find("got -2"), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsAValueOutsideTheChoicesWithASuggestion) {
  Outcome r = read_all({{"mode", "lineer"}});
  ASSERT_FALSE(r.status);
  const std::string m = message(r.status);
  EXPECT_NE(m.find("\"lineer\" is not one of linear | step | cubic"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean \"linear\""), std::string::npos) << m;
}

TEST(OptionReader, RejectsAFarValueOutsideTheChoicesWithoutASuggestion) {
  Outcome r = read_all({{"mode", "bezier"}});
  ASSERT_FALSE(r.status);
  EXPECT_EQ(message(r.status).find("did you mean"), std::string::npos) << message(r.status);
}

TEST(OptionReader, RejectsAnUnknownOptionWithASuggestion) {
  Outcome r = read_all({{"fpss", "30"}});
  ASSERT_FALSE(r.status);
  const std::string m = message(r.status);
  EXPECT_NE(m.find("unknown option 'fpss'"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'fps'"), std::string::npos) << m;
  EXPECT_NE(m.find("options: loop, passes, fps"), std::string::npos) << m;
}

TEST(OptionReader, RejectsAnUnknownOptionOfAStageWithoutOptions) {
  MapOptionSource source({{"level", "3"}}, "here");
  OptionReader in(&source, "load");
  Status s = in.finish();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("unknown option 'level'"), std::string::npos) << s.error().message();
  EXPECT_NE(s.error().message().find("takes no options"), std::string::npos) << s.error().message();
}

TEST(OptionReader, FinishReportsTheFirstErrorAndAllErrorsEveryOne) {
  MapOptionSource source({{"fps", "-1"}, {"mode", "nope"}, {"unknown", "1"}}, "test.yaml:3:5");
  OptionReader in(&source, "imaginary");
  double fps = 30;
  std::string mode = "fast";
  in.read("fps", fps, {.doc = "rate", .min = 0, .min_exclusive = true});
  in.read("mode", mode, {.doc = "how", .choices = {"fast", "slow"}});
  Status s = in.finish();
  ASSERT_FALSE(s);
  EXPECT_NE(message(s).find("option 'fps'"), std::string::npos) << message(s);
  const std::vector<Error> all = in.all_errors();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_NE(all[0].message().find("option 'fps'"), std::string::npos) << all[0].message();
  EXPECT_NE(all[1].message().find("\"nope\" is not one of"), std::string::npos) << all[1].message();
  EXPECT_NE(all[2].message().find("unknown option 'unknown'"), std::string::npos) << all[2].message();
}

TEST(OptionReader, ACommaIsAListSeparatorOnlyForAListOption) {
  // --set validate.joint_name_pattern='^[A-Z]{1,3}$' and --animations walk,run, both flags text.
  MapOptionSource source({{"pattern", "^[A-Z]{1,3}$"}, {"names", "walk, run"}, {"only", "[a,b]"}}, "here");
  OptionReader in(&source, "imaginary");
  std::string pattern, only;
  std::vector<std::string> names;
  in.read("pattern", pattern, {.doc = "a regex"});
  in.read("names", names, {.doc = "a list"});
  in.read("only", only, {.doc = "a string"});
  EXPECT_EQ(pattern, "^[A-Z]{1,3}$");
  EXPECT_EQ(names, (std::vector<std::string>{"walk", "run"}));
  const std::vector<Error> errors = in.all_errors();
  ASSERT_EQ(errors.size(), 1u) << "a bracketed list stays a list, which a string option refuses";
  EXPECT_NE(errors[0].message().find("option 'only'"), std::string::npos) << errors[0].message();
}

TEST(OptionReader, RecordsEffectiveValuesExactly) {
  // The up-to-date record compares these: values that differ must read differently.
  auto effective = [](std::vector<std::pair<std::string, std::string>> given) {
    MapOptionSource source(std::move(given), "here");
    OptionReader in(&source, "imaginary");
    double fps = 30;
    std::vector<std::string> names;
    in.read("fps", fps, {.doc = "rate"});
    in.read("names", names, {.doc = "list"});
    return in.effective();
  };
  EXPECT_NE(effective({{"fps", "29.97"}}), effective({{"fps", "29.97003"}}));
  EXPECT_EQ(effective({{"fps", "29.97"}})[0], "fps=29.97");
  EXPECT_EQ(effective({})[0], "fps=30") << "defaults are recorded too";
  EXPECT_EQ(effective({{"names", "a,b"}})[1], "names=[\"a\",\"b\"]");
}

TEST(OptionReader, RejectsAMissingRequiredOption) {
  MapOptionSource source({}, "test.yaml:9:3");
  OptionReader in(&source, "imaginary");
  std::string target;
  in.read("target", target, {.doc = "where to", .required = true});
  Status s = in.finish();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message().find("option 'target': is required"), std::string::npos)
      << s.error().message();
  EXPECT_EQ(s.error().message().rfind("test.yaml:9:3", 0), 0u) << s.error().message();
}

TEST(OptionReader, AcceptsAGivenRequiredOption) {
  MapOptionSource source({{"target", "hips"}}, "here");
  OptionReader in(&source, "imaginary");
  std::string target;
  in.read("target", target, {.doc = "where to", .required = true});
  ASSERT_TRUE(in.finish());
  EXPECT_EQ(target, "hips");
}

TEST(OptionReader, LeavesTheValueUntouchedOnError) {
  Outcome r = read_all({{"fps", "-3"}});
  ASSERT_FALSE(r.status);
  EXPECT_EQ(r.options.fps, Options{}.fps);
}

TEST(OptionReader, ReportsWhetherAnOptionWasGiven) {
  MapOptionSource source({{"fps", "24"}}, "here");
  OptionReader in(&source, "imaginary");
  EXPECT_TRUE(in.given("fps"));
  EXPECT_FALSE(in.given("mode"));
}

TEST(OptionReader, PositionsAStageErrorAtTheOption) {
  MapOptionSource source({{"fps", "24"}}, "test.yaml:4:7");
  OptionReader in(&source, "imaginary");
  Error e = in.error("fps", "does not divide the source rate");
  EXPECT_EQ(e.message().rfind("test.yaml:4:7", 0), 0u) << e.message();
  EXPECT_NE(e.message().find("option 'fps': does not divide the source rate"), std::string::npos)
      << e.message();
}

TEST(OptionReader, NamesAVerbFlagAsTyped) {
  MapOptionSource source({{"fps", "0"}}, "resample", MapOptionSource::Names::flags);
  OptionReader in(&source, "imaginary");
  Options o;
  declare(in, o);
  EXPECT_EQ(message(in.finish()), "resample: --fps: must be > 0, got 0");
  EXPECT_EQ(in.error("fps", "does not divide the source rate").message(),
            "resample: --fps: does not divide the source rate");
}

TEST(OptionReader, RefusesABigNumberWhereTheRangeIsOpen) {
  Outcome r = read_all({{"tolerance", "1e308"}});
  EXPECT_EQ(message(r.status), "test.yaml:3:5 tolerance: stage 'imaginary': option 'tolerance': "
                               "must be within +-1e9 (no option takes more), got 1e308");
}

TEST(FlagName, SpellsAnOptionAsAFlag) { EXPECT_EQ(flag_name("max_gap_s"), "--max-gap-s"); }

TEST(ReadNumber, AcceptsEveryDecimalSpelling) {
  for (auto [text, value] : std::vector<std::pair<const char*, double>>{
           {"30", 30}, {"-0.5", -0.5}, {".5", 0.5}, {"+2", 2}, {"1e-4", 1e-4}, {"1e9", 1e9}, {"-1e9", -1e9}}) {
    auto v = read_number(text, false, {});
    ASSERT_TRUE(v) << text << ": " << v.error().message();
    EXPECT_EQ(*v, value) << text;
  }
}

TEST(ReadNumber, RefusesWhatIsNotOneFiniteNumber) {
  for (const char* text : {"", "thirty", "30fps", "0x10", "+-5", "+", "1,5", " 1", "1 "}) {
    auto v = read_number(text, false, {});
    ASSERT_FALSE(v) << text;
    EXPECT_EQ(v.error().message(), "expected a number, got \"" + std::string(text) + "\"") << text;
  }
  for (const char* text : {"nan", "inf", "-inf", "infinity", "1e400"}) {
    auto v = read_number(text, false, {});
    ASSERT_FALSE(v) << text;
    EXPECT_EQ(v.error().message(), "expected a finite number, got " + std::string(text)) << text;
  }
}

TEST(ReadNumber, RefusesBeyondTheTypedBoundOnAnOpenSide) {
  EXPECT_FALSE(read_number("1.0000001e9", false, {}));
  EXPECT_FALSE(read_number("-2e9", false, {.doc = "", .min = 0}));  // below the declared min
  EXPECT_FALSE(read_number("-2e9", false, {.doc = "", .max = 5}));  // below the open lower side
  EXPECT_TRUE(read_number("1e12", false, {.doc = "", .max = 1e12}));  // a declared max may be wider
}

TEST(ReadNumber, ReadsAnIntegerOnlyFromDigits) {
  EXPECT_EQ(*read_number("-12", true, {}), -12);
  for (const char* text : {"1.5", "1e3", "1.0", "2147483648e0"}) {
    auto v = read_number(text, true, {});
    ASSERT_FALSE(v) << text;
    EXPECT_EQ(v.error().message(), "expected an integer, got \"" + std::string(text) + "\"") << text;
  }
  EXPECT_FALSE(read_number("99999999999999999999", true, {}));  // past long long
  EXPECT_FALSE(read_number("2147483648", true, {}));            // past the 1e9 bound
}

TEST(OptionReader, DescribingOnlyRecordsEveryDeclarationWithItsDefault) {
  OptionReader in(nullptr, "imaginary");
  EXPECT_TRUE(in.describing_only());
  Options o;
  declare(in, o);
  EXPECT_TRUE(in.finish());
  const auto& d = in.declared();
  ASSERT_EQ(d.size(), 8u);
  EXPECT_EQ(d[0].name, "loop");
  EXPECT_EQ(d[0].type, OptionType::boolean);
  EXPECT_EQ(d[0].default_value, "false");
  EXPECT_EQ(d[1].name, "passes");
  EXPECT_EQ(d[1].type, OptionType::integer);
  EXPECT_EQ(d[1].default_value, "2");
  EXPECT_EQ(d[1].range, ">= 0, <= 10");
  EXPECT_EQ(d[2].name, "fps");
  EXPECT_EQ(d[2].type, OptionType::number);
  EXPECT_EQ(d[2].default_value, "30");
  EXPECT_EQ(d[2].unit, "Hz");
  EXPECT_EQ(d[2].doc, "output rate");
  EXPECT_EQ(d[2].range, "> 0");
  EXPECT_EQ(d[3].default_value, "0.001");
  EXPECT_EQ(d[4].name, "mode");
  EXPECT_EQ(d[4].type, OptionType::string);
  EXPECT_EQ(d[4].default_value, "\"linear\"");
  EXPECT_EQ(d[4].range, "linear | step | cubic");
  EXPECT_EQ(d[5].default_value, "");  // an empty string has no default to show
  EXPECT_EQ(d[6].type, OptionType::numbers);
  EXPECT_EQ(d[6].default_value, "[1, 2]");
  EXPECT_EQ(d[7].type, OptionType::strings);
  EXPECT_EQ(d[7].default_value, "[]");
  // Nothing was read: the values are still the defaults.
  EXPECT_EQ(o.fps, 30);
  EXPECT_FALSE(in.given("fps"));
}

TEST(OptionReader, DescribingOnlyDoesNotRequireRequiredOptions) {
  OptionReader in(nullptr, "imaginary");
  std::string target;
  in.read("target", target, {.doc = "where to", .required = true});
  EXPECT_TRUE(in.finish());
}

TEST(OptionReader, RecordsDeclarationsAfterAnError) {
  MapOptionSource source({{"loop", "maybe"}}, "here");
  OptionReader in(&source, "imaginary");
  Options o;
  declare(in, o);
  EXPECT_FALSE(in.finish());
  EXPECT_EQ(in.declared().size(), 8u);
}

TEST(OptionTypeNames, AreReadable) {
  EXPECT_EQ(to_string(OptionType::boolean), "bool");
  EXPECT_EQ(to_string(OptionType::integer), "integer");
  EXPECT_EQ(to_string(OptionType::number), "number");
  EXPECT_EQ(to_string(OptionType::string), "string");
  EXPECT_EQ(to_string(OptionType::numbers), "list of numbers");
  EXPECT_EQ(to_string(OptionType::strings), "list of strings");
}

TEST(MapOptionSource, ListsTheGivenNamesInOrder) {
  MapOptionSource source({{"b", "1"}, {"a", "2"}}, "here");
  EXPECT_EQ(source.names(), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(source.where(), "here");
  EXPECT_FALSE(source.get("c").has_value());
}

TEST(MapOptionSource, SplitsBracketedAndCommaListsAndTrimsItems) {
  MapOptionSource source({{"a", "[x,  y ,z]"}, {"b", "p, q"}, {"c", "plain"}}, "here");
  auto a = source.get("a"), b = source.get("b"), c = source.get("c");
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->kind, OptionSource::Value::Kind::list);
  EXPECT_EQ(a->items, (std::vector<std::string>{"x", "y", "z"}));
  // Unbracketed: the text, with its parts for an option that is a list.
  EXPECT_EQ(b->kind, OptionSource::Value::Kind::scalar);
  EXPECT_EQ(b->text, "p, q");
  EXPECT_EQ(b->items, (std::vector<std::string>{"p", "q"}));
  EXPECT_EQ(c->kind, OptionSource::Value::Kind::scalar);
  EXPECT_EQ(c->text, "plain");
}

TEST(DidYouMean, SuggestsTheClosestCandidate) {
  const std::vector<std::string> stages = {"load", "passthrough", "write", "resample", "validate"};
  EXPECT_EQ(did_you_mean("lod", stages), "load");
  EXPECT_EQ(did_you_mean("writ", stages), "write");
  EXPECT_EQ(did_you_mean("resampel", stages), "resample");
  EXPECT_EQ(did_you_mean("valdate", stages), "validate");
}

TEST(DidYouMean, SuggestsForASwapOfTwoNeighbouringLetters) {
  // The commonest typo: two letters swapped. Plain Levenshtein counts it as two edits, which the
  // threshold (a third of the word) rejects for short names.
  EXPECT_EQ(did_you_mean("wirte", {"load", "passthrough", "write"}), "write");
  EXPECT_EQ(did_you_mean("fsp", {"fps", "times", "start"}), "fps");
  EXPECT_EQ(did_you_mean("laod", {"load", "passthrough", "write"}), "load");
}

TEST(DidYouMean, SuggestsTheFullNameForATruncatedOne) {
  // A user who types a short form of a long stage name (the brief's own example) should be told
  // the full name: "passthru" is three insertions away from "passthrough".
  EXPECT_EQ(did_you_mean("passthru", {"load", "passthrough", "write"}), "passthrough");
  EXPECT_EQ(did_you_mean("resamp", {"load", "resample", "write"}), "resample");
}

TEST(DidYouMean, SuggestsNothingForAnUnrelatedWord) {
  EXPECT_EQ(did_you_mean("banana", {"load", "passthrough", "write"}), "");
  EXPECT_EQ(did_you_mean("x", {"fps", "mode"}), "");
}

TEST(DidYouMean, SuggestsNothingFromNoCandidates) { EXPECT_EQ(did_you_mean("fps", {}), ""); }

TEST(DidYouMean, ReturnsAnExactMatch) { EXPECT_EQ(did_you_mean("fps", {"mode", "fps"}), "fps"); }

}  // namespace
}  // namespace skelpipe
