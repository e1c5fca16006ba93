// Gait state machine on synthetic foot-force sequences (docs/controller.md, gait state).
#include <gtest/gtest.h>

#include <vector>

#include "model/nms/gait_state.hpp"

namespace nms = nw::model::nms;

namespace {
struct Sim {
  nms::GaitParams p;
  nms::GaitState s = nms::initial_gait_state(0);
  std::array<nms::RunningMean, 2> mean{nms::RunningMean(50), nms::RunningMean(50)};
  double t = 0;
  std::vector<double> strikes_R, strikes_L, takeoffs_R;
  // One 1 ms tick with instantaneous loads fR, fL [N].
  void tick(double fR, double fL, double pitch = 0.0) {
    nms::GaitInputs in;
    in.t = t;
    in.load = {fR, fL};
    in.load_mean = {mean[0].push(fR), mean[1].push(fL)};
    in.foot_pitch = {pitch, pitch};
    in.walk_start = 0.0;
    nms::update_gait(p, s, in);
    if (s.leg[0].strike) strikes_R.push_back(t);
    if (s.leg[1].strike) strikes_L.push_back(t);
    if (s.leg[0].takeoff) takeoffs_R.push_back(t);
    t += 0.001;
  }
};
}  // namespace

TEST(NmsGait, RunningMeanOverItsWindow) {
  nms::RunningMean m(4);
  EXPECT_DOUBLE_EQ(m.push(4), 4);
  EXPECT_DOUBLE_EQ(m.push(8), 6);
  m.push(0);
  m.push(0);
  EXPECT_DOUBLE_EQ(m.mean(), 3);
  EXPECT_DOUBLE_EQ(m.push(4), 3);    // 8, 0, 0, 4: the first sample left the window
  EXPECT_DOUBLE_EQ(m.push(2), 1.5);  // 0, 0, 4, 2
}

TEST(NmsGait, SwingStanceStrikesAndTrailingOnASyntheticGait) {
  Sim g;
  // 0.5 s of double support: no transitions (no-transition window 0.2 s, loaded anyway).
  for (int k = 0; k < 500; ++k) g.tick(140, 140);
  EXPECT_FALSE(g.s.leg[0].swing);
  EXPECT_EQ(g.s.trailing, 0);  // the first swing leg starts as trailing
  // Right foot unloaded to 30 N: above the 50 N first-step threshold? No: 30 < 50 -> take-off
  // once unloaded for more than 5 ms (instantaneous and mean below 50 N).
  int ticks_to_takeoff = -1;
  for (int k = 0; k < 300; ++k) {
    g.tick(30, 250);
    if (g.s.leg[0].swing && ticks_to_takeoff < 0) ticks_to_takeoff = k;
  }
  ASSERT_GT(ticks_to_takeoff, 5);  // the 50-sample mean must fall below 50 N first
  EXPECT_LT(ticks_to_takeoff, 60);
  EXPECT_TRUE(g.s.leg[0].swing);
  EXPECT_EQ(g.s.supporting, 1);
  EXPECT_EQ(g.s.trailing, -1);  // single support
  // Right touch-down: a strike flag for exactly one tick, right becomes supporting.
  const double t_td = g.t;
  g.tick(200, 200);
  ASSERT_EQ(g.strikes_R.size(), 1u);
  EXPECT_NEAR(g.strikes_R[0], t_td, 1e-12);
  EXPECT_FALSE(g.s.leg[0].swing);
  EXPECT_EQ(g.s.supporting, 0);
  EXPECT_EQ(g.s.strikes, 1);
  g.tick(200, 200);
  EXPECT_FALSE(g.s.leg[0].strike);
  // Double support: once the landing (right) leg's mean exceeds the left's, left is trailing.
  for (int k = 0; k < 100; ++k) g.tick(260, 60);
  EXPECT_EQ(g.s.trailing, 1);
  // After the first strike the threshold is 20 N: 30 N no longer unloads the left foot.
  for (int k = 0; k < 200; ++k) g.tick(270, 30);
  EXPECT_FALSE(g.s.leg[1].swing);
  for (int k = 0; k < 100; ++k) g.tick(270, 5);
  EXPECT_TRUE(g.s.leg[1].swing);
  EXPECT_EQ(g.s.trailing, -1);
  // A left touch-down earlier than 0.15 s after its take-off is ignored.
  for (int k = 0; k < 50; ++k) g.tick(270, 100);
  EXPECT_TRUE(g.s.leg[1].swing);
  EXPECT_TRUE(g.strikes_L.empty());
  for (int k = 0; k < 150; ++k) g.tick(270, 100);
  EXPECT_EQ(g.strikes_L.size(), 1u);
  EXPECT_FALSE(g.s.leg[1].swing);
}

TEST(NmsGait, NoStrikeWithTheFootPitchedAndNoTransitionInTheStartWindow) {
  Sim g;
  for (int k = 0; k < 150; ++k) g.tick(0, 250);  // inside the 0.2 s window: nothing happens
  EXPECT_FALSE(g.s.leg[0].swing);
  for (int k = 0; k < 100; ++k) g.tick(0, 250);
  EXPECT_TRUE(g.s.leg[0].swing);
  // Loaded but with the foot pitched beyond 0.6 rad: no touch-down.
  for (int k = 0; k < 100; ++k) g.tick(200, 200, 0.7);
  EXPECT_TRUE(g.s.leg[0].swing);
  g.tick(200, 200, 0.1);
  EXPECT_FALSE(g.s.leg[0].swing);
  EXPECT_EQ(g.strikes_R.size(), 1u);
}

TEST(NmsGait, MinimumStanceBeforeTakeOff) {
  Sim g;
  for (int k = 0; k < 300; ++k) g.tick(0, 250);
  for (int k = 0; k < 20; ++k) g.tick(200, 200);  // right touch-down, then unloaded right away
  ASSERT_EQ(g.strikes_R.size(), 1u);
  const double t_td = g.strikes_R[0];
  for (int k = 0; k < 400; ++k) g.tick(0, 250);
  ASSERT_EQ(g.takeoffs_R.size(), 2u);
  EXPECT_GE(g.takeoffs_R.back() - t_td, g.p.min_stance - 1e-9);
  EXPECT_LT(g.takeoffs_R.back() - t_td, g.p.min_stance + 0.003);
}
