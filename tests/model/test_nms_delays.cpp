// Sensory pathways: each delay line delays by its number of ticks (docs/controller.md, sensory pathways).
#include <gtest/gtest.h>

#include "model/nms/delays.hpp"

namespace nms = nw::model::nms;

TEST(NmsDelays, LineDelaysByItsTicksAndReturnsZeroUntilFull) {
  for (int d : {0, 1, 2, 4, 9, 63}) {
    nms::DelayLine line(d);
    for (int k = 0; k < 200; ++k) {
      line.push(100.0 + k);
      const double expected = k < d ? 0.0 : 100.0 + (k - d);
      ASSERT_EQ(line.out(), expected) << "d = " << d << " k = " << k;
    }
  }
  nms::DelayLine big(1000);  // clamped to the capacity
  EXPECT_EQ(big.delay_ticks(), nms::DelayLine::kMaxDelayTicks);
}

TEST(NmsDelays, PathwaysUseTheSpecTicksPerSignalClass) {
  nms::SensoryPathways p;  // defaults: long 9, medium 4, short 2, lateral 0
  for (int k = 0; k < 30; ++k) {
    nms::SensoryInputs s;
    s.F_SOL = {1.0 * k, -1.0 * k};
    s.l_TA[0] = k;
    s.F_VAS[1] = k;
    s.knee[0] = k;
    s.load[1] = k;
    s.trunk_pitch = k;
    s.hip_roll[0] = k;
    s.com_lat[1] = k;
    p.push(s);
    const auto& d = p.delayed();
    auto delayed = [&](int ticks) { return k < ticks ? 0.0 : static_cast<double>(k - ticks); };
    ASSERT_EQ(d.F_SOL[0], delayed(9));
    ASSERT_EQ(d.F_SOL[1], -delayed(9));
    ASSERT_EQ(d.l_TA[0], delayed(9));
    ASSERT_EQ(d.F_VAS[1], delayed(4));
    ASSERT_EQ(d.knee[0], delayed(4));
    ASSERT_EQ(d.load[1], delayed(2));
    ASSERT_EQ(d.trunk_pitch, delayed(2));
    ASSERT_EQ(d.hip_roll[0], delayed(0));
    ASSERT_EQ(d.com_lat[1], delayed(0));
  }
  nms::DelayTicks nominal{10, 5, 3, 1};
  nms::SensoryPathways q(nominal);
  for (int k = 0; k < 20; ++k) {
    nms::SensoryInputs s;
    s.F_GAS[0] = k;
    s.trunk_roll = k;
    q.push(s);
    ASSERT_EQ(q.delayed().F_GAS[0], k < 10 ? 0.0 : k - 10.0);
    ASSERT_EQ(q.delayed().trunk_roll, k < 1 ? 0.0 : k - 1.0);
  }
}
