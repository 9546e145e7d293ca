#include "engine/rl/obs_history.h"

#include <gtest/gtest.h>

namespace engine {
namespace {

Observation Obs(float base) {
  Observation o{};
  for (int d = 0; d < kObsDim; ++d) o[d] = base + static_cast<float>(d);
  return o;
}

std::vector<float> Slot(const ObservationHistory& h, int slot) {
  return {h.data() + slot * kObsDim, h.data() + (slot + 1) * kObsDim};
}

std::vector<float> Vec(const Observation& o) { return {o.begin(), o.end()}; }

TEST(ObservationHistory, ResetFillsEverySlotWithTheFirstObservation) {
  ObservationHistory h(3);
  EXPECT_EQ(h.dim(), 3 * kObsDim);
  h.Reset(Obs(10));
  for (int slot = 0; slot < 3; ++slot) EXPECT_EQ(Slot(h, slot), Vec(Obs(10))) << slot;
}

TEST(ObservationHistory, PushKeepsTheNewestFirstAndDropsTheOldest) {
  ObservationHistory h(3);
  h.Reset(Obs(10));
  h.Push(Obs(20));
  EXPECT_EQ(Slot(h, 0), Vec(Obs(20)));
  EXPECT_EQ(Slot(h, 1), Vec(Obs(10)));
  EXPECT_EQ(Slot(h, 2), Vec(Obs(10)));
  h.Push(Obs(30));
  h.Push(Obs(40));
  EXPECT_EQ(Slot(h, 0), Vec(Obs(40)));
  EXPECT_EQ(Slot(h, 1), Vec(Obs(30)));
  EXPECT_EQ(Slot(h, 2), Vec(Obs(20)));
  h.Reset(Obs(50));  // a new episode forgets the old one entirely
  for (int slot = 0; slot < 3; ++slot) EXPECT_EQ(Slot(h, slot), Vec(Obs(50)));
}

TEST(ObservationHistory, LengthOneIsTheObservationItself) {
  ObservationHistory h(1);
  h.Reset(Obs(1));
  h.Push(Obs(2));
  EXPECT_EQ(Slot(h, 0), Vec(Obs(2)));
  EXPECT_EQ(h.dim(), kObsDim);
}

}  // namespace
}  // namespace engine
