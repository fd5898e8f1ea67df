#include "skelpipe/model/key_times.h"

#include <gtest/gtest.h>

#include <span>
#include <utility>
#include <vector>

namespace skelpipe {
namespace {

const std::vector<double> kTimes = {0.0, 0.5, 1.25};

TEST(KeyTimes, ReadsAsTheVectorItWasMadeFrom) {
  const KeyTimes t(kTimes);
  EXPECT_EQ(t.size(), 3u);
  EXPECT_FALSE(t.empty());
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_EQ(t[1], 0.5);
  EXPECT_EQ(t.back(), 1.25);
  EXPECT_EQ(std::vector<double>(t.begin(), t.end()), kTimes);
  EXPECT_EQ(t.vector(), kTimes);
  const std::vector<double>& as_vector = t;
  EXPECT_EQ(as_vector, kTimes);
  const std::span<const double> as_span = t;
  EXPECT_EQ(as_span.data(), t.data());
  EXPECT_EQ(as_span.size(), 3u);
}

TEST(KeyTimes, EmptyByDefaultAndAfterClear) {
  KeyTimes t;
  EXPECT_TRUE(t.empty());
  EXPECT_EQ(t.size(), 0u);
  EXPECT_EQ(t.begin(), t.end());
  EXPECT_TRUE(t.vector().empty());
  t = {1.0, 2.0};
  EXPECT_EQ(t.size(), 2u);
  t.clear();
  EXPECT_TRUE(t.empty());
  EXPECT_EQ(t, KeyTimes());
}

TEST(KeyTimes, ACopySharesTheArray) {
  const KeyTimes a(kTimes);
  const KeyTimes b = a;  // NOLINT(performance-unnecessary-copy-initialization): the copy is the test
  EXPECT_TRUE(b.shares_with(a));
  EXPECT_EQ(b.data(), a.data());
  EXPECT_EQ(a, b);
  // Equal times made separately are equal without sharing.
  const KeyTimes c(kTimes);
  EXPECT_FALSE(c.shares_with(a));
  EXPECT_EQ(c, a);
  EXPECT_NE(c, KeyTimes({0.0, 0.5}));
  EXPECT_FALSE(KeyTimes().shares_with(KeyTimes()));
}

TEST(KeyTimes, EveryChangeIsMadeToTimesOfItsOwn) {
  const KeyTimes original(kTimes);
  {
    KeyTimes t = original;
    t.set(0, -1.0);
    EXPECT_EQ(t.vector(), (std::vector<double>{-1.0, 0.5, 1.25}));
  }
  {
    KeyTimes t = original;
    t.push_back(2.0);
    EXPECT_EQ(t.vector(), (std::vector<double>{0.0, 0.5, 1.25, 2.0}));
  }
  {
    KeyTimes t = original;
    t.pop_back();
    EXPECT_EQ(t.vector(), (std::vector<double>{0.0, 0.5}));
  }
  {
    KeyTimes t = original;
    t.resize(1);
    EXPECT_EQ(t.vector(), (std::vector<double>{0.0}));
  }
  {
    KeyTimes t = original;
    t = std::vector<double>{7.0};
    EXPECT_EQ(t.vector(), (std::vector<double>{7.0}));
  }
  {
    KeyTimes t = original;
    t.clear();
    EXPECT_TRUE(t.empty());
  }
  EXPECT_EQ(original.vector(), kTimes);  // none of the changes reached the shared array
}

TEST(KeyTimes, AnUnsharedArrayIsChangedInPlace) {
  KeyTimes t(kTimes);
  const double* before = t.data();
  t.set(2, 3.0);
  EXPECT_EQ(t.data(), before);
  EXPECT_EQ(t.back(), 3.0);
  KeyTimes grown;
  for (int i = 0; i < 100; ++i) grown.push_back(i);  // the view follows every reallocation
  EXPECT_EQ(grown.size(), 100u);
  EXPECT_EQ(grown.back(), 99.0);
  EXPECT_EQ(grown.data(), grown.vector().data());
}

TEST(KeyTimes, AMovedFromObjectIsEmpty) {
  KeyTimes a(kTimes);
  const double* data = a.data();
  KeyTimes b(std::move(a));
  EXPECT_EQ(b.data(), data);
  EXPECT_EQ(b.vector(), kTimes);
  EXPECT_TRUE(a.empty());  // NOLINT(bugprone-use-after-move): what is left is the test
  EXPECT_EQ(a.begin(), a.end());
  KeyTimes c;
  c = std::move(b);
  EXPECT_EQ(c.data(), data);
  EXPECT_TRUE(b.empty());  // NOLINT(bugprone-use-after-move)
}

}  // namespace
}  // namespace skelpipe
