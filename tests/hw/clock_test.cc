// The clocks a flight runs on: the real one sleeps, the simulated one moves only when every
// participant sleeps, and then straight to the next deadline.
#include "hw/clock.h"

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace hw {
namespace {

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

TEST(RealClock, SleepsUntilTheDeadlineAndNotForAPastOne) {
  Clock* clock = RealClock();
  const double t0 = clock->Now();
  EXPECT_GT(t0, 0.0);
  clock->SleepUntil(t0 - 1.0);  // already past: returns at once
  clock->SleepFor(0.02);
  EXPECT_GE(clock->Now() - t0, 0.02);
  EXPECT_EQ(RealClock(), clock);  // one shared clock
}

TEST(SimClock, ALoneSleeperJumpsStraightToItsDeadline) {
  SimClock clock(5.0);
  EXPECT_EQ(clock.Now(), 5.0);
  const double wall0 = WallSeconds();
  clock.SleepFor(3600.0);  // an hour of simulated time
  EXPECT_EQ(clock.Now(), 3605.0);
  EXPECT_LT(WallSeconds() - wall0, 1.0);
  clock.SleepUntil(10.0);  // in the past
  EXPECT_EQ(clock.Now(), 3605.0);
}

// Two participants sleeping in steps of 3 and 5 (simulated ms): they wake in the merged order of
// their deadlines, each at its own deadline, on every run.
TEST(SimClock, ParticipantsWakeInDeadlineOrderAtTheirDeadlines) {
  SimClock clock(1.0);
  std::mutex mutex;
  std::vector<std::pair<int, double>> wakes;  // (who, simulated ms since the start)
  auto sleeper = [&](int who, double step_s, int n) {
    for (int i = 0; i < n; ++i) {
      clock.SleepFor(step_s);
      std::lock_guard<std::mutex> lock(mutex);
      wakes.emplace_back(who, (clock.Now() - 1.0) * 1e3);
    }
    clock.RemoveParticipant();
  };
  clock.AddParticipant();
  clock.AddParticipant();
  std::thread three(sleeper, 3, 0.003, 5);  // 3, 6, 9, 12, 15 ms
  std::thread five(sleeper, 5, 0.005, 3);   // 5, 10, 15 ms
  three.join();
  five.join();
  ASSERT_EQ(wakes.size(), 8u);
  const std::vector<double> expected_three = {3, 6, 9, 12, 15}, expected_five = {5, 10, 15};
  std::vector<double> seen_three, seen_five;
  for (size_t i = 0; i < wakes.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(wakes[i - 1].second, wakes[i].second + 1e-9) << i;
    }
    (wakes[i].first == 3 ? seen_three : seen_five).push_back(wakes[i].second);
  }
  ASSERT_EQ(seen_three.size(), expected_three.size());
  ASSERT_EQ(seen_five.size(), expected_five.size());
  for (size_t i = 0; i < expected_three.size(); ++i)
    EXPECT_NEAR(seen_three[i], expected_three[i], 1e-9) << i;
  for (size_t i = 0; i < expected_five.size(); ++i)
    EXPECT_NEAR(seen_five[i], expected_five[i], 1e-9) << i;
}

// A participant that is busy (here: blocked on the test, as a thread computing would be) holds
// the time still for everyone; once it sleeps or leaves, the others go on.
TEST(SimClock, TimeStandsStillWhileAParticipantIsBusy) {
  SimClock clock(1.0);
  clock.AddParticipant();  // the busy one
  clock.AddParticipant();  // the sleeper
  std::atomic<bool> woke{false};
  std::thread sleeper([&] {
    clock.SleepFor(0.01);
    woke = true;
    clock.RemoveParticipant();
  });
  std::promise<void> release;
  std::thread busy([&] {
    release.get_future().wait();
    clock.SleepFor(0.5);
    clock.RemoveParticipant();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // wall time passes ...
  EXPECT_FALSE(woke);                                          // ... simulated time does not
  EXPECT_EQ(clock.Now(), 1.0);
  release.set_value();
  sleeper.join();
  busy.join();
  EXPECT_TRUE(woke);
  EXPECT_DOUBLE_EQ(clock.Now(), 1.5);
}

TEST(SimClock, AParticipantLeavingLetsTheSleepersGoOn) {
  SimClock clock(1.0);
  ClockParticipation self(&clock);  // this thread takes part and does not sleep
  clock.AddParticipant();
  std::atomic<bool> woke{false};
  std::thread sleeper([&] {
    clock.SleepFor(0.25);
    woke = true;
    clock.RemoveParticipant();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(woke);
  self.Leave();
  self.Leave();  // once is enough: a second Leave does nothing
  sleeper.join();
  EXPECT_TRUE(woke);
  EXPECT_DOUBLE_EQ(clock.Now(), 1.25);
}

}  // namespace
}  // namespace hw
