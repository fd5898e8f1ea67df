// Contact detection on synthetic foot tracks whose contacts are known by construction.
#include "skelpipe/kin/contacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace skelpipe {
namespace {

// A foot at 60 Hz that stands still on [0, 0.5) s and [1.0, 1.5) s and swings after each (up by
// `lift`, forward by `stride`), with `jitter` of noise on the planted frames; `scale` scales
// everything (a rig in centimetres is scale 100).
struct Track {
  std::vector<double> times;
  std::vector<Vec3> positions;
};
Track walk(double scale = 1, double lift = 0.12, double stride = 0.6, double jitter = 0) {
  Track t;
  double x = 0;
  for (int f = 0; f <= 120; ++f) {
    const double s = f / 60.0;
    t.times.push_back(s);
    const double phase = std::fmod(s, 1.0);  // stance [0, 0.5), swing [0.5, 1)
    double y = 0.05;                        // the ankle's height above the floor when planted
    double px = x;
    if (phase >= 0.5) {
      const double u = (phase - 0.5) / 0.5;
      y += lift * std::sin(std::numbers::pi * u);
      px = x + stride * (0.5 - 0.5 * std::cos(std::numbers::pi * u));
    } else if (f > 0 && std::fmod((f - 1) / 60.0, 1.0) >= 0.5) {
      x += stride;  // landed: the next stance stands a stride further
      px = x;
    }
    const double noise = jitter * ((f * 7919) % 13 - 6) / 6.0;
    t.positions.push_back(scale * Vec3(px + noise, y, 0));
  }
  return t;
}

TEST(Contacts, FindsBothStancesOfAWalkWithAutomaticThresholds) {
  const Track t = walk();
  const Contacts c = detect_contacts(t.times, t.positions, Vec3(0, 1, 0), 1.8, {});
  ASSERT_EQ(c.intervals.size(), 2u);
  EXPECT_EQ(c.intervals[0].first, 0u);
  EXPECT_NEAR(t.times[c.intervals[0].last], 0.5, 2.0 / 60);
  EXPECT_NEAR(t.times[c.intervals[1].first], 1.0, 2.0 / 60);
  EXPECT_NEAR(t.times[c.intervals[1].last], 1.5, 2.0 / 60);
  EXPECT_NEAR(c.floor_m, 0.05, 1e-12);
  EXPECT_NEAR(c.max_height_m, 0.09, 1e-12) << "5% of the rig's height beats a quarter of the lift";
}

TEST(Contacts, AutomaticThresholdsFollowTheRigsSize) {
  const Track m = walk(1), cm = walk(100);
  const Contacts a = detect_contacts(m.times, m.positions, Vec3(0, 1, 0), 1.8, {});
  const Contacts b = detect_contacts(cm.times, cm.positions, Vec3(0, 1, 0), 180, {});
  ASSERT_EQ(a.intervals.size(), b.intervals.size());
  for (std::size_t i = 0; i < a.intervals.size(); ++i) {
    EXPECT_EQ(a.intervals[i].first, b.intervals[i].first);
    EXPECT_EQ(a.intervals[i].last, b.intervals[i].last);
  }
  EXPECT_NEAR(b.max_speed_mps, 100 * a.max_speed_mps, 1e-9);
  EXPECT_NEAR(b.max_height_m, 100 * a.max_height_m, 1e-9);
}

TEST(Contacts, GivenThresholdsAreUsedAsGiven) {
  const Track t = walk();
  ContactDetection d;
  d.max_speed_mps = 0.01;
  d.max_height_m = 0.001;
  const Contacts c = detect_contacts(t.times, t.positions, Vec3(0, 1, 0), 1.8, d);
  EXPECT_EQ(c.max_speed_mps, 0.01);
  EXPECT_EQ(c.max_height_m, 0.001);
  EXPECT_EQ(c.intervals.size(), 2u);
}

TEST(Contacts, HysteresisKeepsAJitteringFootPlanted) {
  // Noise that crosses the entry threshold but not 1.5 times it: one contact per stance.
  const Track t = walk(1, 0.12, 0.6, 0.0012);
  ContactDetection d;
  d.max_speed_mps = 0.05;  // the jitter moves the planted foot at up to 0.072 m/s
  d.min_duration_s = 0;    // keep every piece, to count them
  const Contacts with = detect_contacts(t.times, t.positions, Vec3(0, 1, 0), 1.8, d);
  EXPECT_EQ(with.intervals.size(), 2u);
  d.exit_factor = 1.0;  // no hysteresis: the stances break up
  const Contacts without = detect_contacts(t.times, t.positions, Vec3(0, 1, 0), 1.8, d);
  EXPECT_GT(without.intervals.size(), 2u);
}

TEST(Contacts, ShortContactsAreDropped) {
  const Track t = walk();
  ContactDetection d;
  d.min_duration_s = 0.6;  // both stances last 0.5 s
  EXPECT_TRUE(detect_contacts(t.times, t.positions, Vec3(0, 1, 0), 1.8, d).intervals.empty());
}

TEST(Contacts, UpMayBeAnyAxis) {
  Track t = walk();
  for (Vec3& p : t.positions) p = Vec3(p.x, -p.z, p.y);  // Z up
  const Contacts c = detect_contacts(t.times, t.positions, Vec3(0, 0, 1), 1.8, {});
  EXPECT_EQ(c.intervals.size(), 2u);
  EXPECT_NEAR(c.floor_m, 0.05, 1e-12);
}

}  // namespace
}  // namespace skelpipe
