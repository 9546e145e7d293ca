// The CRTP emulator spoken to with raw packets over a real UDP socket: the setpoint watchdog
// (level out after 500 ms, motors off after 2 s), log block errors as the firmware reports them,
// and Multi-ranger readings from the World with 32767 for "no reading".
#include "hw/fake_crazyflie.h"

#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "hw/crtp_commander.h"
#include "hw/crtp_log.h"
#include "hw/crtp_toc.h"
#include "hw/udp_link.h"
#include "tests/hw/hw_test_util.h"

namespace hw {
namespace {

using testing_util::NowS;
using testing_util::WaitUntil;

class FakeCrazyflieTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = engine::MakeRepresentativeWorld(engine::PresetPaper());
    fake_ = std::make_unique<FakeCrazyflie>(world_, FakeCrazyflieConfig{});
    ASSERT_OK(fake_->Start());
    ASSERT_GT(fake_->port(), 0);
    StatusOr<std::unique_ptr<UdpLink>> link = UdpLink::Open(fake_->uri());
    ASSERT_TRUE(link.ok()) << link.status().ToString();
    link_ = std::move(link).value();
  }

  // Sends `request` and returns the first reply `match` accepts (other packets are skipped).
  template <class Match>
  CrtpPacket Exchange(const CrtpPacket& request, Match match) {
    EXPECT_OK(link_->Send(request));
    const double deadline = NowS() + 1.0;
    CrtpPacket p;
    while (NowS() < deadline) {
      StatusOr<bool> got = link_->Receive(50, &p);
      EXPECT_TRUE(got.ok());
      if (got.ok() && *got && match(p)) return p;
    }
    ADD_FAILURE() << "no reply to " << PacketToString(request);
    return CrtpPacket{};
  }

  LogControlReply Control(const CrtpPacket& request) {
    const CrtpPacket reply =
        Exchange(request, [](const CrtpPacket& p) { return p.Is(CrtpPort::kLog, 1); });
    StatusOr<LogControlReply> r = DecodeLogControlReply(reply);
    EXPECT_TRUE(r.ok());
    return r.ok() ? *r : LogControlReply{};
  }

  uint16_t LogVarId(const std::string& name) {
    const CrtpPacket info = Exchange(EncodeTocInfoRequest(CrtpPort::kLog),
                                     [](const CrtpPacket& p) { return p.Is(CrtpPort::kLog, 0); });
    const uint16_t count = DecodeTocInfo(CrtpPort::kLog, info)->count;
    for (uint16_t id = 0; id < count; ++id) {
      const CrtpPacket item = Exchange(EncodeTocItemRequest(CrtpPort::kLog, id),
                                       [](const CrtpPacket& p) { return p.Is(CrtpPort::kLog, 0); });
      StatusOr<std::optional<TocItem>> d = DecodeTocItem(CrtpPort::kLog, item);
      if (d.ok() && d->has_value() && (*d)->full_name() == name) return id;
    }
    ADD_FAILURE() << name << " not in the emulator's TOC";
    return 0;
  }

  engine::World world_;
  std::unique_ptr<FakeCrazyflie> fake_;
  std::unique_ptr<UdpLink> link_;
};

TEST_F(FakeCrazyflieTest, WatchdogLevelsOutAt500msAndStopsMotorsAt2s) {
  HlTakeOffLand takeoff;
  takeoff.height_m = 0.5f;
  takeoff.duration_s = 0.5f;
  const CrtpPacket request = EncodeHlTakeOff(takeoff);
  const CrtpPacket reply =
      Exchange(request, [&request](const CrtpPacket& p) { return IsHlReplyTo(p, request); });
  EXPECT_EQ(HlReplyError(reply), kErrnoOk);
  ASSERT_GE(WaitUntil([&] { return fake_->state().z_m > 0.45f; }, 2.0), 0.0);
  EXPECT_EQ(fake_->state().mode, FakeFlightMode::kHighLevel);

  // Fly +y (clear from the start) on hover setpoints at 20 Hz, then go silent.
  HoverSetpoint sp;
  sp.vy_mps = 0.4f;
  sp.z_m = 0.5f;
  for (int i = 0; i < 8; ++i) {
    ASSERT_OK(link_->Send(EncodeHover(sp, 10)));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(fake_->state().mode, FakeFlightMode::kLowLevel) << i;
  }
  EXPECT_GT(fake_->state().vy_mps, 0.3f);

  double level_out_age = -1, off_age = -1;
  float vy_at_1500ms = 1.0f, z_in_level_out = 0.0f;
  const double start = NowS();
  while (NowS() - start < 3.0 && off_age < 0) {
    const FakeCrazyflieState s = fake_->state();
    if (s.mode == FakeFlightMode::kLowLevel) {
      EXPECT_LT(s.setpoint_age_s, 0.52);
    }
    if (s.mode == FakeFlightMode::kLevelOut && level_out_age < 0) level_out_age = s.setpoint_age_s;
    if (s.mode == FakeFlightMode::kLevelOut && s.setpoint_age_s > 1.5 && vy_at_1500ms == 1.0f) {
      vy_at_1500ms = s.vy_mps;
      z_in_level_out = s.z_m;
    }
    if (s.mode == FakeFlightMode::kLocked) off_age = s.setpoint_age_s;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_GT(level_out_age, 0.5);
  EXPECT_LT(level_out_age, 0.6);  // the emulator ticks every 5 ms; slack for a loaded machine
  EXPECT_LT(std::fabs(vy_at_1500ms), 0.05f);  // levelled out: the velocity died away
  EXPECT_NEAR(z_in_level_out, 0.5f, 0.05f);   // ... at the same height
  EXPECT_GT(off_age, 2.0);
  EXPECT_LT(off_age, 2.1);
  EXPECT_FALSE(fake_->state().motors_on);
  ASSERT_GE(WaitUntil([&] { return fake_->state().z_m == 0.0f; }, 1.0), 0.0);  // fell
  EXPECT_FALSE(fake_->state().flying);
  // Locked: the high-level commander is refused until a reboot.
  const CrtpPacket again =
      Exchange(request, [&request](const CrtpPacket& p) { return IsHlReplyTo(p, request); });
  EXPECT_EQ(HlReplyError(again), kErrnoBusy);
}

TEST_F(FakeCrazyflieTest, LogBlockErrorsAsTheFirmwareReportsThem) {
  const uint16_t x = LogVarId("stateEstimate.x");
  EXPECT_EQ(Control(EncodeLogReset()).error, kErrnoOk);
  EXPECT_EQ(Control(*EncodeLogCreateBlock(1, {{LogType::kFloat, x}})).error, kErrnoOk);
  EXPECT_EQ(Control(*EncodeLogCreateBlock(1, {{LogType::kFloat, x}})).error, kErrnoExists);
  EXPECT_EQ(Control(*EncodeLogCreateBlock(2, {{LogType::kFloat, 999}})).error, kErrnoNoEntry);
  EXPECT_EQ(
      Control(*EncodeLogCreateBlock(3, std::vector<LogVariable>(7, {LogType::kFloat, x}))).error,
      kErrnoE2Big);  // 28 bytes
  EXPECT_EQ(
      Control(*EncodeLogAppendBlock(1, std::vector<LogVariable>(6, {LogType::kFloat, x}))).error,
      kErrnoE2Big);  // 4 + 24 bytes
  EXPECT_EQ(Control(EncodeLogStartBlock(9, 10)).error, kErrnoNoEntry);
  EXPECT_EQ(Control(EncodeLogDeleteBlock(1)).error, kErrnoOk);
  EXPECT_EQ(fake_->state().log_blocks, 0);
}

TEST_F(FakeCrazyflieTest, RangesFromTheWorldWithNoReadingBeyondReach) {
  const std::vector<std::string> names = {"range.front", "range.left", "range.back", "range.right"};
  std::vector<LogVariable> vars;
  for (const std::string& n : names) vars.push_back({LogType::kUint16, LogVarId(n)});
  EXPECT_EQ(Control(EncodeLogReset()).error, kErrnoOk);
  EXPECT_EQ(Control(*EncodeLogCreateBlock(0, vars)).error, kErrnoOk);
  EXPECT_EQ(Control(EncodeLogStartBlock(0, 10)).error, kErrnoOk);
  const CrtpPacket data =
      Exchange(NullPacket(), [](const CrtpPacket& p) { return p.Is(CrtpPort::kLog, 2); });
  StatusOr<LogData> d = DecodeLogData(data);
  ASSERT_TRUE(d.ok());
  double mm[4];
  ASSERT_OK(DecodeLogValues(std::vector<LogType>(4, LogType::kUint16), d->values.data(),
                            d->values_size, mm));
  // At the start (0, -3): -x sees nothing within 4 m (the wall is exactly at reach), -y the
  // wall 1 m away; all compared with the engine's own ray cast.
  const std::array<float, 4> truth = engine::CastLasers(world_, world_.start, 4.0f);
  for (int i = 0; i < 4; ++i) {
    if (truth[static_cast<size_t>(i)] >= 4.0f - 1e-3f) {
      EXPECT_EQ(mm[i], 32767) << names[static_cast<size_t>(i)];
    } else {
      EXPECT_NEAR(mm[i], double(truth[static_cast<size_t>(i)]) * 1000.0, 1.0)
          << names[static_cast<size_t>(i)];
    }
  }
  EXPECT_EQ(mm[2], 32767);  // -x really is out of reach here
  EXPECT_NEAR(mm[3], 1000, 1);
}

}  // namespace
}  // namespace hw
