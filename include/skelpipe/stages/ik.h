// Stage `ik`: foot locking, reach targets and joint limits, solved per frame with damped least
// squares (kin/ik_solver.h, KINEMATICS.md "Jacobians and inverse kinematics") or the analytic
// two-bone solution, written back as new rotation keys of the joints that moved.
//
// For each selected animation (`animations`, default all) of the skin (`skin`, default the first
// skin whose joints hold the first constraint's effector):
//   frames     `fps` > 0: 0, 1/fps, ... and the clip's last key (resample_times(): an off-grid
//              end is kept, so the clip keeps its duration and its end pose is solved); `fps` 0: the key
//              times of every channel that moves a joint of a chain (its own or a node's above
//              it). The clip is sampled once at these frames (sample_clip).
//   chains     each constraint's chain: the joints from `chain_root` down to `effector` (joints by
//              name or node index; chain_root must be the effector or an ancestor of it). Only the
//              chain's joints turn for it.
//   lock_contacts  contacts: detect_contacts (kin/contacts.h: hysteresis, `auto` thresholds from
//              the rig's height and the clip; the thresholds used are in the report) on the
//              effector's world track of the source clip, or the intervals of `frames` (frame
//              indices, inclusive). During a contact the effector holds one point: the plain
//              mean of its source world positions over the interval's frames (all three
//              coordinates), so the height held is the effector joint's (the ankle's, not the
//              sole's) mean height over the contact, neither contact detection's floor_m nor a
//              plane fitted to the ground; and, with `orientation`, its world rotation at the
//              interval's middle frame. Over `blend_s` before the first and after the last
//              frame the correction eases in and out in joint space (a displacement map: M.
//              Gleicher, "Motion editing with spacetime constraints", I3D 1997; J. Lee, S. Y.
//              Shin, "A hierarchical approach to interactive motion editing for human-like
//              figures", SIGGRAPH 1999): nothing is solved there; each joint j of the chain gets
//              the displacement solved at the contact's nearer edge frame e (its first frame for
//              the window before it, its last for the one after), d_j = q_j(e) q_src_j(e)^-1 of
//              its local rotations, scaled in the tangent space by a weight w of the frame:
//              q_j(f) = exp(w(f) log d_j) q_src_j(f), w(e) = 1. A window stops at the
//              neighbouring contact of the same effector (it is shortened to the gap); its far
//              end is the first frame at least that time (blend_s or the gap) from e, where w = 0
//              (the frames between are the window's). The release is put where the source moves
//              slowly (ik_release_schedule): for the window's key intervals k (between
//              consecutive frames from e to the far end, dt_k), s_k the source's largest local
//              angular speed over the chain's joints in k and D = max_j |log d_j|, the part dw_k
//              >= 0 of the release done in k (summing to 1) minimises max_k (s_k + D dw_k /
//              dt_k), by water filling; w is its sum from the far end (0) to e (1). (A window
//              that runs past the clip's first or last frame counts the time beyond it as one
//              more interval, moving as the clip's outermost one: the release is not done by the
//              clip's end, w > 0 there.) The bound: in interval k each chain joint turns at
//              most at s_k + D dw_k / dt_k (the source's step, conjugated, keeps its angle; SO(3)'s
//              exp does not lengthen distances), which is the water level L in every interval the
//              window releases in and the source's own s_k (>= L) in the others; so the chain's
//              peak in the window is at most max(L, the source's peak there), the lowest peak any
//              schedule of the window can promise, and the source's own wherever the slow
//              intervals can take the whole turn below it. (An ease in time alone, a
//              smoothstep, put Fox's knee's release where the source knee is fastest.) Where
//              the windows of two contacts overlap their w log d_j are summed (as are those of
//              two constraints whose chains share the joint), each scheduled alone: the bound is
//              then s_k plus the sum of their D dw_k / dt_k. Limits (below) are projected
//              after, which the bound does not cover. The edges are
//              solved first, as every held frame: from the source pose, with the constraints
//              held there (and no other constraint's blend: a joint it shares with a window of
//              another constraint there would get that window's share again). Outside contacts and windows the constraint is inactive (w = 0).
//              Without root.adjust_height,
//              detected contacts (not given `frames`) are fitted to the leg: their ends are
//              trimmed while the held point is beyond kIkReachMargin x the chain's length from the
//              chain root's source position (a contact running into the lift-off or starting
//              before the landing, where the leg would snap straight), the held point taken again
//              over what is left. The figures (slide, contacts) are over the contacts as held
//              (so fitted); the frames trimmed and the contacts dropped (nowhere within reach)
//              are counted (contact_frames_trimmed, contacts_dropped) and each trimmed or dropped
//              contact gives a warning IK_CONTACT_TRIMMED at its detected first frame, naming the
//              frames and how far beyond the reach the held point was.
//   reach      target: `node` (that node's world position, and rotation with `orientation`, per
//              frame), `position` [x, y, z] (world), or `joint` (that joint's world track; with
//              `time_s`, its pose at that one time: "the effector's pose from another frame").
//              Active at every frame (`frames: all`) or at the frames inside the ranges of
//              `frames` (seconds), with full weight: a reach target switches on and off at the
//              ranges' bounds without easing (the pose may jump there).
//   solve      all constraints held at a frame (w == 1: a contact's frames, a reach's) solve
//              together: one IkSolver::solve_dls problem whose joints are the union of the chains
//              of the constraints active there (held or in a blend window; each joint's parent
//              the nearest ancestor in the union; the rest of the skeleton is a fixed frame),
//              built from the sampled frame, each target with its `weight`, started from the
//              frame's source pose with the blend windows' displacements applied (so a reach or
//              the other foot's contact is solved on top of a blended pose, a shared joint
//              included). (Not from the previous frame's solution: a warm start carries the
//              solution's drift in the chains' null space along, so that the pose does not
//              return to the source where the constraint ends: 128 rad/s at a knee of
//              CMU_01_01. From the source, the solution is the smallest correction of each
//              frame.) A frame where only blend windows are active is not solved: its blended
//              pose, projected onto the limits, is the output.
//              `solver.method: two_bone` solves each active constraint alone with
//              solve_two_bone (its chain must be exactly hip, knee, effector; the pole is the
//              chain root's parent frame's +Z, glTF's forward, used only for a straight leg).
//   limits     per joint, Euler angles in `sequence` (math/euler.h), degrees; enforced by
//              projection (project_onto_limit, kin/ik_solver.h: clamped after every step, solved
//              on from there). A limited joint's source rotation (in a blend window: blended) is
//              projected at every frame, solved or not (the start pose of a solve; the output
//              itself where nothing is solved), so every output frame of a limited joint is within its limits. The
//              limit applies to the joint's rotation relative to its nearest ancestor among the
//              chains' joints (its local rotation when that is its parent, or it has none).
//   root       `adjust_height`: the nearest joint above every chain root (the hips) is
//              lowered along +Y, as little as needed for the planted feet to be reachable
//              (L. Kovar, J. Schreiner, M. Gleicher, "Footskate cleanup for motion capture
//              editing", SCA 2002): per frame the largest drop d >= 0 over the lock_contacts
//              constraints held there (w == 1) with |target - (hip - d up)| <= kIkReachMargin x the
//              chain's length (hip = the chain root's source position), then smoothed in time
//              (a running maximum over +-h, then a running mean over +-h, h = the largest blend_s
//              or 0.1 s: never below the per-frame need), and written as the root's translation
//              channel at the frames. The smoothing spreads the drop up to 2h beyond the frames
//              where a contact is held: those frames change too (the hips lower; in a blend window
//              the legs keep their eased rotations under the lowered hips).
//   write-back only joints whose rotation changed at some frame get a new rotation channel
//              (LINEAR, at the frames, through finish_keys / set_channel); at frames where they
//              were not solved its keys are the source's samples (equal to float32 rounding).
//              Every other channel is left as it was (byte for byte). Source channels that were
//              STEP or CUBICSPLINE are replaced by LINEAR keys: each gives a warning
//              IK_INTERPOLATION_CHANGED (path animations[i].channels[c], naming the node; no
//              time). With `fps` 0 (the frames hold the source's keys) the keys keep the source's
//              motion between two frames where the channel is untouched (keys_keeping_source in
//              ik.cc): a STEP source gets a key with the held value kIkStepLeftFraction of the
//              segment before each jump; a CUBICSPLINE segment is cut into 2^m equal pieces, the
//              fewest (m <= log2 kIkMaxSourceSplit) whose chords stay within kIkSourceChordRad
//              (rotation) or kIkSourceChordRad x H (the root's translation) of the curve at their
//              middles. Between solved (or blended) frames the keys are LINEAR, so the motion
//              there changes between the frames; with `fps` > 0 everywhere between them.
//
// Report (IkReport; stage figures "animations[i].constraints[c].NAME" and "animations[i].NAME",
// see ik_report_figures):
//   frames_constrained   frames at which the constraint's target was solved for (w == 1)
//   frames_blended       lock_contacts: frames in its blend windows (eased, not solved; w < 1, and
//                        0 where the schedule releases nothing before them)
//   residual_{before,after}_{max,mean}_m  |effector - target| over the frames_constrained, in the
//                        source pose / after solving
//   contacts             lock_contacts: the contacts held
//   slide_{before,after}_m  lock_contacts: over the contacts held, the largest horizontal (orthogonal
//                        to +Y) distance of the effector from where it is at the contact's first
//                        frame; the max over contacts. Before: the source; after: the output.
//   skating_ratio_{before,after}  lock_contacts: the fraction of all frames at which the
//                        effector is below 5 cm above the floor (contacts' floor_m) and moves
//                        horizontally faster than 0.5 m/s (central differences, as
//                        effector_speeds); both thresholds scaled by H / 1.8 m, H the rig's
//                        height (skeleton_height), so a rig in centimetres is measured alike.
//   frames_out_of_reach  frames_constrained whose residual after solving exceeds
//                        kIkOutOfReachFactor x solver.tolerance_m
//   max_speed_mps, max_height_m  lock_contacts with detected contacts: the contact thresholds
//                        used (not reported with given `frames`, where none is used)
//   iterations_mean / iterations_max  per solved frame (dls steps tried; two_bone: 0)
//   joints_at_limit      joints a limit clamped at some frame (in a step or in the start /
//                        source pose), their names as the figure's label (limited_joints)
//   frames_clamped_unsolved  frames where nothing was solved but a limit clamped the source (or
//                        blended) pose
//   contact_frames_trimmed, contacts_dropped  lock_contacts: see lock_contacts
//   animations[i].vertex_error_{max_m,mean_m,worst_time_s,worst_vertex}  the stage (run_ik) on an
//                        asset with a skinned mesh: how far the edit moved the skinned vertices
// Series (for the `report` stage's charts), per lock_contacts constraint at the frames:
//   foot_height_{before,after}_m  the effector's height above the contacts' floor (floor_m)
//   foot_speed_{before,after}_mps  its horizontal speed (as skating_ratio measures it)
// Warnings (IkWarning): IK_UNREACHABLE, one per contiguous run of out-of-reach frames of one
// constraint, at the run's first frame, "effector LeftFoot, 3.2 cm short" (the largest
// residual of the run); `strict`: apply_ik fails instead, naming the same. IK_CONTACT_TRIMMED
// and IK_INTERPOLATION_CHANGED (above) stay warnings under strict.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "skelpipe/error.h"
#include "skelpipe/kin/contacts.h"
#include "skelpipe/math/euler.h"
#include "skelpipe/math/types.h"
#include "skelpipe/model/scene.h"
#include "skelpipe/stages/option_reader.h"
#include "skelpipe/stages/stage.h"

namespace skelpipe {

// A frame counts as out of reach when the distance left exceeds this times solver.tolerance_m.
inline constexpr double kIkOutOfReachFactor = 10;
// root.adjust_height keeps a planted leg's hip-to-target distance within this part of its length.
inline constexpr double kIkReachMargin = 0.99;
// A replaced CUBICSPLINE channel keeps its curve between untouched frames to this chord error
// (rad; a translation: this x the rig's height), cut into at most kIkMaxSourceSplit pieces.
inline constexpr double kIkSourceChordRad = 1e-4;
inline constexpr int kIkMaxSourceSplit = 64;
// A replaced STEP channel keeps its held value up to this part of a segment before its jump.
inline constexpr double kIkStepLeftFraction = 1e-3;

enum class IkMethod { dls, two_bone };

struct IkSolverOptions {
  IkMethod method = IkMethod::dls;
  int max_iterations = 30;
  double tolerance_m = 1e-4;
  double max_step_deg = 45;
};

enum class IkConstraintKind { lock_contacts, reach };
enum class IkTargetKind { node, position, joint };

struct IkConstraint {
  IkConstraintKind kind = IkConstraintKind::lock_contacts;
  std::string effector;    // joint name or node index
  std::string chain_root;  // joint name or node index; the effector itself or an ancestor
  double weight = 1.0;
  bool orientation = false;  // lock_contacts default true (set by the reader)
  // lock_contacts
  ContactDetection detect;                  // max_speed_mps / max_height_m nullopt: auto
  std::vector<NumberRange> contact_frames;  // given: these frame intervals, no detection
  double blend_s = 0.1;
  // reach
  IkTargetKind target = IkTargetKind::position;
  std::string target_name;                  // node (name or index) / joint (name or node index)
  Vec3 target_position{0.0};
  std::optional<double> target_time_s;      // joint: its pose at this time, not its track
  std::vector<NumberRange> frames_s;        // empty: every frame
};

struct IkJointLimit {
  std::string joint;  // name or node index
  EulerSequence sequence{{0, 1, 2}, true};
  Vec3 min_deg{0.0}, max_deg{0.0};
};

struct IkOptions {
  IkSolverOptions solver;
  std::vector<IkConstraint> constraints;
  std::vector<IkJointLimit> limits;
  bool adjust_height = false;  // root.adjust_height
  bool strict = false;
  std::vector<std::string> animations;  // names or indices; empty: all
  double fps = 0;                       // 0: the key times of the channels moving the chains
  std::string skin;                     // name or index; empty: see the header
};

struct IkConstraintReport {
  IkConstraintKind kind = IkConstraintKind::lock_contacts;
  std::string effector;  // the joint's name
  std::size_t frames_constrained = 0, frames_out_of_reach = 0, contacts = 0;
  std::size_t frames_blended = 0;  // lock_contacts: frames in a blend window (eased, not solved)
  std::size_t contact_frames_trimmed = 0, contacts_dropped = 0;  // lock_contacts, detected contacts
  double residual_before_max_m = 0, residual_before_mean_m = 0;
  double residual_after_max_m = 0, residual_after_mean_m = 0;
  double slide_before_m = 0, slide_after_m = 0;               // lock_contacts
  double skating_ratio_before = 0, skating_ratio_after = 0;   // lock_contacts
  double max_speed_mps = 0, max_height_m = 0;                 // lock_contacts: thresholds used
  bool detected = false;  // lock_contacts: contacts detected (not given `frames`), the thresholds used
  // lock_contacts, per frame (IkAnimationReport::times): the effector's height above the contacts'
  // floor (floor_m) and its horizontal speed (as skating_ratio measures it), in the source / in
  // the written clip sampled again.
  std::vector<double> foot_height_before_m, foot_height_after_m;
  std::vector<double> foot_speed_before_mps, foot_speed_after_mps;
};

struct IkAnimationReport {
  std::size_t animation = 0;
  std::string name;
  std::size_t frames = 0, frames_solved = 0;
  std::vector<double> times;  // the frames' times (s)
  double iterations_mean = 0;
  int iterations_max = 0;
  int joints_at_limit = 0;
  std::vector<std::string> limited_joints;  // their names
  std::size_t frames_clamped_unsolved = 0;  // frames nothing was solved at where a limit clamped
  double root_drop_max_m = 0;              // root.adjust_height
  std::vector<std::string> moved_joints;   // names of the joints given new rotation channels
  std::vector<IkConstraintReport> constraints;
};

// code "IK_UNREACHABLE", path "animations[0]", message "effector LeftFoot, 3.2 cm short", time_s.
using IkWarning = StageWarning;

struct IkReport {
  std::vector<IkAnimationReport> animations;
  std::vector<IkWarning> warnings;
};

// Solves and writes back, as the header says. Only the new channels are kept while the clips are
// solved (and set into the scene once every clip is), never a copy of a whole clip. Errors (nothing is changed then): a joint that is
// not a joint of the skin (with a did-you-mean), a chain_root that is not the effector or an
// ancestor of it, a two_bone chain that is not three joints, contact frames outside the clip or
// a range (frames) with first after last or below 0, a
// limit on a joint in no chain, an unknown node target, and with `strict` an unreachable target.
Result<IkReport> apply_ik(Scene& scene, const IkOptions& options);

// A blend window's release schedule (lock_contacts above). For the window's intervals k,
// durations dt_s[k] > 0 (s) and the source chain's largest local angular speed there speed[k] >= 0
// (rad/s), and an edge displacement of largest angle angle_rad: the parts dw[k] >= 0 of the
// release, summing to 1, that minimise max_k (speed[k] + angle_rad dw[k] / dt_s[k]), by water
// filling: dw[k] = max(0, (L - speed[k]) dt_s[k] / angle_rad), the level L where they sum to 1.
// Returns L: every interval with dw[k] > 0 moves at speed[k] + angle_rad dw[k] / dt_s[k] == L,
// every other has speed[k] >= L; the peak is max(L, max speed). angle_rad 0 (nothing to release):
// dw[k] = dt_s[k] / sum dt_s (even in time), and it returns max speed, the peak. `dw` has the
// size of the others; nothing is allocated.
double ik_release_schedule(std::span<const double> dt_s, std::span<const double> speed, double angle_rad,
                           std::span<double> dw);

// The verb's --lock EFFECTOR:CHAIN_ROOT, split at the ':' where both sides name joints of the
// scene's skins (joint names may hold ':', as "mixamorig:LeftFoot"), or node indices. With one
// ':' and no such split, there; none or several such splits: an error listing the candidates.
Result<std::pair<std::string, std::string>> split_ik_lock(const Scene& scene, const std::string& text);

// The report as stage figures (names in the header) and, per lock_contacts constraint, the series
// "animations[i].constraints[c].foot_height_{before,after}_m" (unit "m", label "LeftFoot height
// before") and "...foot_speed_{before,after}_mps" ("m/s", "LeftFoot speed after") over the frames,
// which the `report` stage draws.
void ik_report_figures(const IkReport& report, StageReport& out);

// The stage's work on a loaded asset: apply_ik, with its figures, series and warnings put into
// `out`, and the skinned-vertex error of the edit (stages/vertex_error_report.h: taken before,
// reported after; the figures "animations[i].vertex_error_*" when the asset has a skinned mesh).
// The `ik` verb and the stage both run this.
Result<IkReport> run_ik(io::Asset& asset, const IkOptions& options, StageReport& out);

// The stage's options, each declared once (`skelpipe stages ik`); the verb reads its flags
// through the same declarations.
Result<IkOptions> read_ik_options(OptionReader& in);
std::unique_ptr<Stage> make_ik_stage(IkOptions options);
StageInfo ik_stage_info();

}  // namespace skelpipe
