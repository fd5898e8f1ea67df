// Nested options: maps, lists of maps and lists of one-key maps (variants), read from YAML (as a
// pipeline file gives them), from dotted flags (as a verb gives them) and documented from the one
// declaration. The imaginary stage below has the shape of the IK stage's options.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "skelpipe/stages/option_reader.h"
#include "stages/yaml_options.h"

namespace skelpipe {
namespace {

struct Solver {
  std::string method = "dls";
  int max_iterations = 30;
  double tolerance_m = 1e-4;
};
struct Constraint {
  std::string kind;
  std::string effector;
  double weight = 1;
  bool orientation = false;
};
struct Options {
  Solver solver;
  std::vector<Constraint> constraints;
  std::vector<std::string> ignored_codes;
  bool strict = false;
};

void declare(OptionReader& in, Options& o) {
  in.read_map("solver", {.doc = "how each frame is solved"}, [&](OptionReader& s) {
    s.read("method", o.solver.method, {.doc = "solver", .choices = {"dls", "two_bone"}});
    s.read("max_iterations", o.solver.max_iterations, {.doc = "iterations per frame", .min = 1});
    s.read("tolerance_m", o.solver.tolerance_m, {.doc = "stop below", .unit = "m", .min = 0});
  });
  auto effector = [&](std::string kind) {
    return [&o, kind](OptionReader& c, std::size_t) {
      Constraint k{kind, "", 1, false};
      c.read("effector", k.effector, {.doc = "joint name", .required = true});
      c.read("weight", k.weight, {.doc = "weight", .min = 0});
      if (kind == "lock_contacts") c.read("orientation", k.orientation, {.doc = "hold orientation too"});
      o.constraints.push_back(k);
    };
  };
  in.read_variants("constraints", {.doc = "what to solve for"},
                   {{"lock_contacts", "foot locking", effector("lock_contacts")},
                    {"reach", "reach a target", effector("reach")}});
  in.read_list(
      "ignore", {.doc = "codes to ignore"},
      [&](OptionReader& item, std::size_t) {
        std::string code;
        item.read("code", code, {.doc = "a code"});
        o.ignored_codes.push_back(code);
      },
      "code");
  in.read("strict", o.strict, {.doc = "fail on warnings"});
}

struct Outcome {
  Options options;
  std::vector<Error> errors;
  std::vector<std::string> effective;
};

Outcome read_yaml(const std::string& text, std::vector<OptionValueOverride> overrides = {}) {
  YamlOptionSource source("p.yaml", YAML::Load(text), "p.yaml:1:1", std::move(overrides));
  OptionReader in(&source, "ik");
  Outcome out;
  declare(in, out.options);
  out.errors = in.all_errors();
  out.effective = in.effective();
  return out;
}

std::string messages(const Outcome& o) {
  std::string all;
  for (const Error& e : o.errors) all += e.message() + "\n";
  return all;
}

TEST(NestedOptions, ReadsMapsVariantsAndListsFromYaml) {
  Outcome o = read_yaml(
      "solver: { method: two_bone, max_iterations: 50 }\n"
      "constraints:\n"
      "  - lock_contacts: { effector: LeftFoot, orientation: true }\n"
      "  - reach:\n"
      "      effector: RightHand\n"
      "      weight: 0.5\n"
      "ignore: [IK_UNREACHABLE, { code: IK_LIMIT }]\n");
  ASSERT_TRUE(o.errors.empty()) << messages(o);
  EXPECT_EQ(o.options.solver.method, "two_bone");
  EXPECT_EQ(o.options.solver.max_iterations, 50);
  EXPECT_DOUBLE_EQ(o.options.solver.tolerance_m, 1e-4);  // the inner default stays
  ASSERT_EQ(o.options.constraints.size(), 2u);
  EXPECT_EQ(o.options.constraints[0].kind, "lock_contacts");
  EXPECT_EQ(o.options.constraints[0].effector, "LeftFoot");
  EXPECT_TRUE(o.options.constraints[0].orientation);
  EXPECT_EQ(o.options.constraints[1].kind, "reach");
  EXPECT_EQ(o.options.constraints[1].effector, "RightHand");
  EXPECT_DOUBLE_EQ(o.options.constraints[1].weight, 0.5);
  EXPECT_EQ(o.options.ignored_codes, (std::vector<std::string>{"IK_UNREACHABLE", "IK_LIMIT"}));
}

TEST(NestedOptions, AMapNotGivenKeepsEveryInnerDefault) {
  Outcome o = read_yaml("strict: true\n");
  ASSERT_TRUE(o.errors.empty()) << messages(o);
  EXPECT_EQ(o.options.solver.method, "dls");
  EXPECT_EQ(o.options.solver.max_iterations, 30);
  EXPECT_TRUE(o.options.constraints.empty());
}

TEST(NestedOptions, AnUnknownInnerKeyIsNamedAtItsPositionWithASuggestionFromItsOwnMap) {
  Outcome o = read_yaml("solver:\n  method: dls\n  max_iteration: 5\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  const std::string m = o.errors[0].message();
  EXPECT_EQ(m.rfind("p.yaml:3:3: ", 0), 0u) << m;
  EXPECT_NE(m.find("unknown option 'solver.max_iteration'"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'max_iterations'"), std::string::npos) << m;
  EXPECT_NE(m.find("options in solver: method, max_iterations, tolerance_m"), std::string::npos) << m;
}

TEST(NestedOptions, AnErrorInsideAListElementNamesTheElementAndItsKey) {
  Outcome o = read_yaml(
      "constraints:\n"
      "  - reach: { effector: A }\n"
      "  - lock_contacts: { effector: B, weight: -1 }\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  const std::string m = o.errors[0].message();
  EXPECT_EQ(m.rfind("p.yaml:3:43: ", 0), 0u) << m;
  EXPECT_NE(m.find("option 'constraints[1].lock_contacts.weight'"), std::string::npos) << m;
  EXPECT_NE(m.find("got -1"), std::string::npos) << m;
}

TEST(NestedOptions, ARequiredInnerKeyMissingIsNamedAtItsMap) {
  Outcome o = read_yaml("constraints:\n  - reach: { weight: 2 }\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  const std::string m = o.errors[0].message();
  EXPECT_EQ(m.rfind("p.yaml:2:12: ", 0), 0u) << m;
  EXPECT_NE(m.find("option 'constraints[0].reach.effector': is required"), std::string::npos) << m;
}

TEST(NestedOptions, AnUnknownVariantGetsASuggestionAndTheKinds) {
  Outcome o = read_yaml("constraints:\n  - lock_contact: { effector: A }\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  const std::string m = o.errors[0].message();
  EXPECT_EQ(m.rfind("p.yaml:2:5: ", 0), 0u) << m;
  EXPECT_NE(m.find("unknown kind 'lock_contact' (did you mean 'lock_contacts'?); kinds: lock_contacts, reach"),
            std::string::npos)
      << m;
}

TEST(NestedOptions, AVariantElementWithTwoKeysIsRefused) {
  Outcome o = read_yaml("constraints:\n  - { reach: { effector: A }, lock_contacts: { effector: B } }\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  EXPECT_NE(o.errors[0].message().find("constraints[0]': must be a map with one key naming its kind"),
            std::string::npos)
      << messages(o);
  EXPECT_TRUE(o.options.constraints.empty());
}

TEST(NestedOptions, EveryMisshapenValueIsOneErrorAtIt) {
  struct Case {
    const char* yaml;
    const char* position;
    const char* says;
  };
  for (const Case& c : {Case{"solver: 3\n", "p.yaml:1:9", "option 'solver': must be a map (KEY: VALUE, ...), got a scalar"},
                        Case{"solver: [a]\n", "p.yaml:1:9", "must be a map (KEY: VALUE, ...), got a list"},
                        Case{"constraints: { reach: {} }\n", "p.yaml:1:14", "must be a list of one-key maps"},
                        Case{"constraints: [reach]\n", "p.yaml:1:15", "constraints[0]': must be a map with one key"},
                        Case{"constraints: [{ reach: 5 }]\n", "p.yaml:1:24", "constraints[0].reach': must be a map"},
                        Case{"ignore: [[A]]\n", "p.yaml:1:10", "ignore[0]': must be a map (KEY: VALUE, ...) or a code"},
                        Case{"ignore: A\n", "p.yaml:1:9", "option 'ignore': must be a list of maps (or of codes)"},
                        Case{"strict: { a: 1 }\n", "p.yaml:1:9", "expected true or false, got a map"}}) {
    SCOPED_TRACE(c.yaml);
    Outcome o = read_yaml(c.yaml);
    ASSERT_EQ(o.errors.size(), 1u) << messages(o);
    const std::string m = o.errors[0].message();
    EXPECT_EQ(m.rfind(std::string(c.position) + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(c.says), std::string::npos) << m;
  }
}

TEST(NestedOptions, AKeyGivenTwiceInsideAnInnerMapIsNamed) {
  Outcome o = read_yaml("solver:\n  method: dls\n  method: two_bone\n");
  ASSERT_EQ(o.errors.size(), 1u) << messages(o);
  EXPECT_EQ(o.errors[0].message().rfind("p.yaml:3:3: ", 0), 0u) << messages(o);
  EXPECT_NE(o.errors[0].message().find("given twice"), std::string::npos) << messages(o);
}

TEST(NestedOptions, AnOverrideReachesIntoAMapGivenOrNot) {
  Outcome given = read_yaml("solver: { method: dls, max_iterations: 10 }\n",
                            {{"solver.max_iterations", "70", "--set ik.solver.max_iterations"}});
  ASSERT_TRUE(given.errors.empty()) << messages(given);
  EXPECT_EQ(given.options.solver.max_iterations, 70);
  EXPECT_EQ(given.options.solver.method, "dls");

  Outcome absent = read_yaml("strict: true\n", {{"solver.method", "two_bone", "--set ik.solver.method"}});
  ASSERT_TRUE(absent.errors.empty()) << messages(absent);
  EXPECT_EQ(absent.options.solver.method, "two_bone");

  Outcome bad = read_yaml("strict: true\n", {{"solver.method", "newton", "--set ik.solver.method"}});
  ASSERT_EQ(bad.errors.size(), 1u) << messages(bad);
  EXPECT_EQ(bad.errors[0].message().rfind("--set ik.solver.method: ", 0), 0u) << messages(bad);
}

TEST(NestedOptions, EffectiveValuesNameInnerKeysByTheirPath) {
  Outcome o = read_yaml("solver: { max_iterations: 12 }\nconstraints: [{ reach: { effector: A } }]\n");
  ASSERT_TRUE(o.errors.empty()) << messages(o);
  auto has = [&](const std::string& entry) {
    return std::find(o.effective.begin(), o.effective.end(), entry) != o.effective.end();
  };
  EXPECT_TRUE(has("solver.max_iterations=12"));
  EXPECT_TRUE(has("solver.method=\"dls\""));
  EXPECT_TRUE(has("constraints[0].reach.effector=\"A\""));
}

TEST(NestedOptions, DottedFlagsFillAnInnerMap) {
  MapOptionSource source({{"solver.max_iterations", "0"}, {"solver.method", "two_bone"}}, "skelpipe ik",
                         MapOptionSource::Names::flags);
  OptionReader in(&source, "ik");
  Options o;
  declare(in, o);
  std::vector<Error> errors = in.all_errors();
  EXPECT_EQ(o.solver.method, "two_bone");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].message(), "skelpipe ik: --solver.max-iterations: must be >= 1, got 0");
}

TEST(RangeOptions, ReadFromYamlPairsFlagsAndTheWordAll) {
  auto read = [](OptionSource& source) {
    OptionReader in(&source, "ik");
    std::vector<NumberRange> frames = {{1, 2}};
    in.read("frames", frames, {.doc = "frames", .min = 0});
    return std::make_pair(frames, in.all_errors());
  };
  YamlOptionSource yaml("p.yaml", YAML::Load("frames: [[12, 30], [40, 55.5]]"), "p.yaml:1:1");
  auto [from_yaml, e1] = read(yaml);
  EXPECT_TRUE(e1.empty());
  EXPECT_EQ(from_yaml, (std::vector<NumberRange>{{12, 30}, {40, 55.5}}));
  MapOptionSource flags({{"frames", "12:30,40:55.5"}}, "skelpipe ik", MapOptionSource::Names::flags);
  auto [from_flags, e2] = read(flags);
  EXPECT_TRUE(e2.empty());
  EXPECT_EQ(from_flags, from_yaml);
  YamlOptionSource all("p.yaml", YAML::Load("frames: all"), "p.yaml:1:1");
  auto [every, e3] = read(all);
  EXPECT_TRUE(e3.empty());
  EXPECT_TRUE(every.empty());
}

TEST(RangeOptions, RefuseWhatIsNoRange) {
  struct Case {
    const char* yaml;
    const char* position;  // the faulty item's, or the option's
  };
  for (const Case& c : {Case{"frames: [12, 30]", "1:10"}, Case{"frames: [[0, 1], [30, 12]]", "1:18"},
                        Case{"frames: [[1, 2, 3]]", "1:10"}, Case{"frames: [[-1, 2]]", "1:10"},
                        Case{"frames: [[a, 2]]", "1:10"}, Case{"frames: { a: 1 }", "1:9"}, Case{"frames: []", "1:9"}}) {
    SCOPED_TRACE(c.yaml);
    YamlOptionSource source("p.yaml", YAML::Load(c.yaml), "p.yaml:1:1");
    OptionReader in(&source, "ik");
    std::vector<NumberRange> frames;
    in.read("frames", frames, {.doc = "frames", .min = 0});
    const std::vector<Error> errors = in.all_errors();
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_EQ(errors[0].message().rfind("p.yaml:" + std::string(c.position) + ": stage 'ik': option 'frames': ", 0), 0u)
        << errors[0].message();
  }
}

TEST(NestedOptions, TheDeclarationDocumentsEveryInnerKey) {
  OptionReader describe(nullptr, "ik");
  Options o;
  declare(describe, o);
  std::vector<std::string> names;
  for (const OptionDescription& d : describe.declared()) names.push_back(d.name);
  EXPECT_EQ(names, (std::vector<std::string>{
                       "solver", "solver.method", "solver.max_iterations", "solver.tolerance_m", "constraints",
                       "constraints[].lock_contacts", "constraints[].lock_contacts.effector",
                       "constraints[].lock_contacts.weight", "constraints[].lock_contacts.orientation",
                       "constraints[].reach", "constraints[].reach.effector", "constraints[].reach.weight",
                       "ignore", "ignore[].code", "strict"}));
  EXPECT_EQ(describe.declared()[0].type, OptionType::map);
  EXPECT_EQ(describe.declared()[4].type, OptionType::list);
  EXPECT_EQ(describe.declared()[2].default_value, "30");
}

// A dotted override into an option the file gives as a list or a scalar reaches nothing: refused,
// not dropped.
TEST(NestedOptions, DottedOverrideIntoAListOrScalarIsRefused) {
  for (const char* text : {"ignore: [IK_UNREACHABLE]\n", "solver: dls\n"}) {
    const std::string option = text[0] == 'i' ? "ignore.code" : "solver.method";
    Outcome o = read_yaml(text, {{option, "IK_LIMIT", "--set ik." + option}});
    ASSERT_FALSE(o.errors.empty()) << text;
    const std::string all = messages(o);
    EXPECT_NE(all.find("--set ik." + option), std::string::npos) << all;
    EXPECT_NE(all.find(text[0] == 'i' ? "is a list in the file" : "is a scalar in the file"), std::string::npos)
        << all;
  }
  // Into a map it still reaches.
  Outcome ok = read_yaml("solver: { method: dls }\n", {{"solver.method", "two_bone", "--set ik.solver.method"}});
  ASSERT_TRUE(ok.errors.empty()) << messages(ok);
  EXPECT_EQ(ok.options.solver.method, "two_bone");
}

}  // namespace
}  // namespace skelpipe
