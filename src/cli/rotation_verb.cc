// skelpipe rotation FROM VALUES...: a conventions calculator. Reads one rotation in any
// representation and prints it in all of them, with skelpipe's conventions (math/conventions.h),
// so a number from another tool can be checked against ours.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/matrix.hpp>
#include <nlohmann/json.hpp>

#include "cli/verbs.h"
#include "skelpipe/stages/option_reader.h"
#include "skelpipe/math/approx.h"
#include "skelpipe/math/euler.h"
#include "skelpipe/math/quat.h"
#include "skelpipe/math/so3.h"

namespace skelpipe::cli {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

constexpr const char* kFooter = R"(FROM and VALUES:
  quat X Y Z W          unit quaternion in glTF order (x, y, z, w); a non-unit one is
                        normalised, with a warning when | |q| - 1 | > 1e-3
  matrix R00 R01 .. R22 3x3 rotation matrix, 9 numbers row by row (R00 R01 R02 R10 ...);
                        re-orthonormalised (polar decomposition) with a warning when
                        max |R^T R - I| > 1e-5
  rotvec X Y Z          rotation vector = unit axis * angle (radians, degrees with --degrees)
  euler:SEQ A B C       Euler angles in the order written (radians, degrees with --degrees).
                        SEQ is three axes from X, Y, Z, e.g. XYZ, ZYX, ZXZ (any of the 6
                        Tait-Bryan and 6 proper sequences). Upper case = intrinsic (about the
                        moving axes): euler:XYZ A B C is R = Rx(A) Ry(B) Rz(C). Lower case =
                        extrinsic (about the fixed axes): euler:xyz A B C is R = Rz(C) Ry(B) Rx(A).
                        As scipy's Rotation.from_euler.

Output: the quaternion (w >= 0), the matrix (row by row), the rotation vector, angle and
axis, and the Euler angles for all 24 sequences (12 intrinsic, 12 extrinsic). Rotations are
active (they move points) and act on column vectors, p' = R p. First and third Euler angles
are in (-180, 180] deg, the middle one in [-90, 90] (Tait-Bryan) or [0, 180] (proper).
In gimbal lock (middle at +-90 deg, or 0 / 180 deg for proper sequences) the third angle as
written is set to 0 and the row is flagged. --degrees applies to every angle, in and out.

Negative values can be written as they are (-0.5, -.5, -1e-3); after "--" every argument is
a value.

Examples:
  skelpipe rotation quat 0 0 0.7071068 0.7071068
  skelpipe rotation euler:XYZ 90 0 45 --degrees
  skelpipe rotation euler:zyx -0.5 1.2 0 --json
  skelpipe rotation rotvec 0 0 3.14159265
  skelpipe rotation matrix 0 -1 0  1 0 0  0 0 1

Exit codes: 0 ok; 1 the values are not a rotation (zero quaternion, det <= 0); 2 usage
(unknown FROM, bad sequence, wrong number of values, a value that is not a finite number
within +-1e9).)";

// CLI11 2.1 prints the hidden TAIL positional as "[]" in the usage line; say what we mean.
class RotationFormatter : public CLI::Formatter {
 public:
  std::string make_usage(const CLI::App*, std::string name) const override {
    return "Usage: " + name + " [OPTIONS] FROM VALUES...\n";
  }
};

struct RotationArgs {
  std::string from;
  std::vector<std::string> values;      // the VALUES positional
  std::vector<std::string> dot_values;  // "-.5" arrives as the hidden option "-." with "5"
  std::string tail;                     // hidden, see add_rotation_verb
  bool degrees = false;
  bool json = false;
  CLI::App* app = nullptr;
  CLI::Option* values_option = nullptr;
  CLI::Option* dot_option = nullptr;
};

int usage_error(const std::string& message) {
  std::cerr << "error: rotation: " << message << " (skelpipe help rotation)\n";
  return kExitUsageError;
}

int data_error(const std::string& message) {
  std::cerr << "error: rotation: " << message << "\n";
  return kExitDataError;
}

void warn(const std::string& message) { std::cerr << "warning: rotation: " << message << "\n"; }

std::string format_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// The VALUES in command-line order. CLI11 sees "-.5" as the short option "-." with value "5"
// (it only treats "-<digit>..." as a positional), so those arrive through a hidden option; the
// app's parse order interleaves them back with the positionals.
std::vector<std::string> ordered_values(const RotationArgs& args) {
  std::vector<std::string> out;
  std::size_t next_value = 0, next_dot = 0;
  for (const CLI::Option* opt : args.app->parse_order()) {
    if (opt == args.values_option && next_value < args.values.size())
      out.push_back(args.values[next_value++]);
    else if (opt == args.dot_option && next_dot < args.dot_values.size())
      out.push_back("-." + args.dot_values[next_dot++]);
  }
  while (next_value < args.values.size()) out.push_back(args.values[next_value++]);
  while (next_dot < args.dot_values.size()) out.push_back("-." + args.dot_values[next_dot++]);
  if (!args.tail.empty()) out.push_back(args.tail);
  return out;
}

// -0.0 prints as "-0"; the sign of a zero carries no meaning here.
double clean(double v) { return v + 0.0; }

struct Report {
  Quat quat;  // canonical, w >= 0
  Mat3 matrix;
  Vec3 rotvec;   // in output units
  double angle;  // in output units
  Vec3 axis;
  std::vector<std::pair<EulerSequence, EulerDecomposition>> euler;  // angles in output units
};

Report make_report(const So3& r, bool degrees) {
  const double unit = degrees ? kDegPerRad : 1.0;
  Report out;
  out.quat = canonical(r.quat());
  out.matrix = to_matrix(out.quat);
  out.rotvec = r.log() * unit;
  const AngleAxis aa = angle_axis(r);
  out.angle = aa.angle * unit;
  out.axis = aa.axis;
  for (const EulerSequence& seq : EulerSequence::all()) {
    EulerDecomposition d = so3_to_euler(seq, r);
    d.angles *= unit;
    out.euler.emplace_back(seq, d);
  }
  return out;
}

void print_json(const Report& rep, bool degrees) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["units"] = degrees ? "deg" : "rad";
  j["quat_xyzw"] = {clean(rep.quat.x), clean(rep.quat.y), clean(rep.quat.z), clean(rep.quat.w)};
  ordered_json m = ordered_json::array();
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) m.push_back(clean(rep.matrix[col][row]));
  j["matrix_row_major"] = m;
  j["rotvec"] = {clean(rep.rotvec.x), clean(rep.rotvec.y), clean(rep.rotvec.z)};
  j["angle"] = clean(rep.angle);
  j["axis"] = {clean(rep.axis.x), clean(rep.axis.y), clean(rep.axis.z)};
  ordered_json euler = ordered_json::object(), lock = ordered_json::object();
  for (const auto& [seq, d] : rep.euler) {
    euler[seq.name()] = {clean(d.angles.x), clean(d.angles.y), clean(d.angles.z)};
    lock[seq.name()] = d.gimbal_lock;
  }
  j["euler"] = euler;
  j["gimbal_lock"] = lock;
  // nlohmann writes the shortest text that reads back as the same double.
  std::cout << j.dump(2) << "\n";
}

void print_text(const Report& rep, bool degrees) {
  const char* unit = degrees ? "deg" : "rad";
  auto row = [](const char* label, std::initializer_list<double> values) {
    std::printf("  %-26s", label);
    for (double v : values) std::printf(" %17.12f", clean(v));
    std::printf("\n");
  };
  const std::string rotvec_label = std::string("rotation vector (") + unit + ")";
  const std::string angle_label = std::string("angle (") + unit + ")";
  std::printf("rotation (active, column vectors; angles in %s)\n", degrees ? "degrees" : "radians");
  row("quaternion (x, y, z, w)", {rep.quat.x, rep.quat.y, rep.quat.z, rep.quat.w});
  for (int r = 0; r < 3; ++r)
    row(r == 0 ? "matrix (row by row)" : "",
        {rep.matrix[0][r], rep.matrix[1][r], rep.matrix[2][r]});
  row(rotvec_label.c_str(), {rep.rotvec.x, rep.rotvec.y, rep.rotvec.z});
  row(angle_label.c_str(), {rep.angle});
  row("axis", {rep.axis.x, rep.axis.y, rep.axis.z});

  for (bool intrinsic : {true, false}) {
    std::printf("\nEuler angles, %s (%s)\n",
                intrinsic ? "intrinsic: upper case, about the moving axes"
                          : "extrinsic: lower case, about the fixed axes",
                unit);
    std::printf("  %-26s %17s %17s %17s\n", "sequence", "first", "second", "third");
    for (const auto& [seq, d] : rep.euler) {
      if (seq.intrinsic != intrinsic) continue;
      std::printf("  %-26s %17.12f %17.12f %17.12f%s\n", seq.name().c_str(), clean(d.angles.x),
                  clean(d.angles.y), clean(d.angles.z), d.gimbal_lock ? "  gimbal lock" : "");
    }
  }
}

int run_rotation(const RotationArgs& args) {
  // What FROM asks for, and how many values.
  enum class From { kQuat, kMatrix, kRotvec, kEuler } from{};
  std::size_t expected = 0;
  std::optional<EulerSequence> seq;
  const std::string_view f = args.from;
  if (f == "quat") {
    from = From::kQuat;
    expected = 4;
  } else if (f == "matrix") {
    from = From::kMatrix;
    expected = 9;
  } else if (f == "rotvec") {
    from = From::kRotvec;
    expected = 3;
  } else if (f.substr(0, 6) == "euler:" || f == "euler") {
    from = From::kEuler;
    expected = 3;
    seq = EulerSequence::parse(f.size() > 6 ? f.substr(6) : std::string_view());
    if (!seq)
      return usage_error("bad Euler sequence in '" + args.from +
                         "': expected euler:SEQ with SEQ three of X, Y, Z, all upper case "
                         "(intrinsic) or all lower case (extrinsic), no axis twice in a row, "
                         "e.g. euler:XYZ, euler:zyx, euler:ZXZ");
  } else {
    return usage_error("unknown FROM '" + args.from +
                       "': expected quat, matrix, rotvec or euler:SEQ (e.g. euler:XYZ)");
  }

  const std::vector<std::string> texts = ordered_values(args);
  if (texts.size() != expected) {
    static const char* kWhat[] = {"x y z w", "R00 R01 R02 R10 R11 R12 R20 R21 R22", "x y z",
                                  "three angles"};
    return usage_error(args.from + " takes " + std::to_string(expected) + " values (" +
                       kWhat[static_cast<int>(from)] + "), got " + std::to_string(texts.size()));
  }
  // Every value is read as every number on the command line is (read_number: finite, within
  // +-1e9, where an angle in radians still resolves 1e-7 rad).
  std::vector<double> v;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const Result<double> x = read_number(texts[i], false, {});
    if (!x) return usage_error(x.error().at("value " + std::to_string(i + 1)).message());
    v.push_back(*x);
  }
  const double in_unit = args.degrees ? 1.0 / kDegPerRad : 1.0;

  So3 r;
  switch (from) {
    case From::kQuat: {
      const Quat q = Quat::xyzw(v[0], v[1], v[2], v[3]);
      const double n = q.norm();
      if (n == 0) return data_error("the zero quaternion (0, 0, 0, 0) is not a rotation");
      if (std::abs(n - 1.0) > kUnitNormTolerance)
        warn("quaternion norm " + format_number(n) + ", expected 1 +/- " +
             format_number(kUnitNormTolerance) + "; normalised");
      r = So3::from_quat(q.normalized());
      break;
    }
    case From::kMatrix: {
      Mat3 m;  // m[column][row]; the input is row by row
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) m[col][row] = v[static_cast<std::size_t>(3 * row + col)];
      const double det = glm::determinant(m);
      if (!(det > 0))
        return data_error("matrix determinant " + format_number(det) +
                          " <= 0: not a rotation (a reflection or singular)");
      const double err = orthonormality_error(m);
      if (err > kOrthonormalTolerance) {
        const std::optional<Mat3> nearest = nearest_rotation(m);
        if (!nearest)
          return data_error("matrix is too close to singular (determinant " + format_number(det) +
                            ") to define a rotation");
        warn("matrix is not orthonormal (max |R^T R - I| = " + format_number(err) +
             ", tolerance " + format_number(kOrthonormalTolerance) +
             "); using the nearest rotation (polar decomposition)");
        m = *nearest;
      }
      r = So3::from_matrix(m);
      break;
    }
    case From::kRotvec:
      r = So3::exp(Vec3(v[0], v[1], v[2]) * in_unit);
      break;
    case From::kEuler:
      r = euler_to_so3(*seq, Vec3(v[0], v[1], v[2]) * in_unit);
      break;
  }

  const Report rep = make_report(r, args.degrees);
  if (args.json)
    print_json(rep, args.degrees);
  else
    print_text(rep, args.degrees);
  return kExitOk;
}

}  // namespace

VerbRun add_rotation_verb(CLI::App& app) {
  auto args = std::make_shared<RotationArgs>();
  CLI::App* sub = app.add_subcommand(
      "rotation",
      "Conventions calculator: convert one rotation between quaternion, matrix, rotation "
      "vector and Euler angles (all 24 sequences)");
  args->app = sub;
  sub->formatter(std::make_shared<RotationFormatter>());
  sub->footer(kFooter);
  sub->add_option("FROM", args->from, "quat | matrix | rotvec | euler:SEQ (see below)")
      ->required();
  // allow_extra_args: VALUES keeps taking positionals, including everything after "--".
  args->values_option = sub->add_option("VALUES", args->values,
                                        "the numbers: 4 for quat, 9 for matrix, 3 otherwise")
                            ->type_name("NUMBER")
                            ->allow_extra_args(true);
  // Hidden. "-.5" is split by CLI11 into the short option "-." and the value "5"; this option
  // catches it (one value per use) so ordered_values() can put it back in place.
  args->dot_option = sub->add_option("-.", args->dot_values, "")
                         ->group("")
                         ->expected(1)
                         ->allow_extra_args(false)
                         ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  // Hidden. A "--" after the first value would otherwise end the subcommand (CLI11 2.1 hands
  // "--" to the parent once no positional *needs* more values); an optional positional that
  // never fills keeps it here, so "rotation euler:XYZ 1 -- -.5 2" works.
  sub->add_option("TAIL", args->tail, "")->group("");
  sub->add_flag("--degrees", args->degrees,
                "angles in degrees, for the input (rotvec, euler) and every output angle");
  sub->add_flag("--json", args->json,
                "print JSON: units, quat_xyzw, matrix_row_major, rotvec, angle, axis, "
                "euler {SEQ: [a, b, c]}, gimbal_lock {SEQ: bool}");
  return [args] { return run_rotation(*args); };
}

}  // namespace skelpipe::cli
