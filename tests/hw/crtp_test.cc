// The CRTP codec against byte layouts written by hand from the protocol brief: every packet type
// the client sends or reads, byte for byte, and the decoders on the same bytes.
#include "hw/crtp.h"

#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "hw/crtp_commander.h"
#include "hw/crtp_localization.h"
#include "hw/crtp_log.h"
#include "hw/crtp_param.h"
#include "hw/crtp_supervisor.h"
#include "hw/crtp_toc.h"
#include "tests/hw/hw_test_util.h"

namespace hw {
namespace {

using testing_util::Bytes;
using testing_util::FromBytes;
using V = std::vector<uint8_t>;

TEST(CrtpHeaderTest, UplinkHeadersAsCflibSendsThem) {
  struct Case {
    CrtpPort port;
    uint8_t channel;
    uint8_t header;
  };
  const Case cases[] = {
      {CrtpPort::kRpyt, 0, 0x3C},
      {CrtpPort::kGenericSetpoint, 0, 0x7C},
      {CrtpPort::kGenericSetpoint, 1, 0x7D},
      {CrtpPort::kHighLevel, 0, 0x8C},
      {CrtpPort::kParam, 0, 0x2C},
      {CrtpPort::kParam, 1, 0x2D},
      {CrtpPort::kParam, 2, 0x2E},
      {CrtpPort::kParam, 3, 0x2F},
      {CrtpPort::kLog, 0, 0x5C},
      {CrtpPort::kLog, 1, 0x5D},
      {CrtpPort::kLocalization, 0, 0x6C},
      {CrtpPort::kLocalization, 1, 0x6D},
      {CrtpPort::kLocalization, 2, 0x6E},
      {CrtpPort::kSupervisor, 0, 0x9C},
      {CrtpPort::kPlatform, 0, 0xDC},
      {CrtpPort::kPlatform, 1, 0xDD},
      {CrtpPort::kLink, 0, 0xFC},
      {CrtpPort::kLink, 1, 0xFD},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(CrtpHeader(c.port, c.channel), c.header) << int(c.port) << ":" << int(c.channel);
    EXPECT_EQ(HeaderPort(c.header), static_cast<uint8_t>(c.port));
    EXPECT_EQ(HeaderChannel(c.header), c.channel);
  }
  // Downlink log data has the link bits cleared.
  EXPECT_EQ(CrtpHeader(CrtpPort::kLog, 2, 0), 0x52);
  EXPECT_EQ(HeaderPort(0x52), 5);
  EXPECT_EQ(HeaderChannel(0x52), 2);
}

TEST(CrtpHeaderTest, NullPacketsAreAnyLinkBitsOnPort15Channel3) {
  for (uint8_t h : {0xFF, 0xF3, 0xF7, 0xFB}) EXPECT_TRUE(IsNullHeader(h)) << int(h);
  for (uint8_t h : {0xFC, 0xFD, 0xFE, 0xF2, 0x7F, 0x73}) EXPECT_FALSE(IsNullHeader(h)) << int(h);
  EXPECT_EQ(Bytes(NullPacket()), V({0xFF}));
}

TEST(CrtpPacketTest, WireFormIsHeaderThenUpTo30Bytes) {
  const V max(31, 0x11);
  EXPECT_EQ(Bytes(FromBytes(max)).size(), 31u);
  EXPECT_FALSE(PacketFromBytes(max.data(), 0).ok());
  const V too_long(32, 0x11);
  EXPECT_FALSE(PacketFromBytes(too_long.data(), too_long.size()).ok());
  const uint8_t data[31] = {};
  EXPECT_FALSE(MakePacket(0x7C, data, 31).ok());
  EXPECT_EQ(PacketToString(FromBytes({0x7C, 0x00, 0xAB})), "7:0 [00 AB]");
}

TEST(CrtpCommanderTest, VelocityWorldSetpoint) {
  VelocityWorldSetpoint sp;
  sp.vx_mps = 1.0f;   // 3F800000
  sp.vy_mps = -0.5f;  // BF000000
  sp.vz_mps = 0.0f;
  sp.yawrate_dps = 10.0f;  // 41200000
  const V modern = {0x7C, 0x08, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00,
                    0xBF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x20, 0x41};
  EXPECT_EQ(Bytes(EncodeVelocityWorld(sp, 9)), modern);
  // Protocol <= 8: legacy id 1 with the yaw rate negated (C1200000).
  const V legacy = {0x7C, 0x01, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00,
                    0xBF, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x20, 0xC1};
  EXPECT_EQ(Bytes(EncodeVelocityWorld(sp, 8)), legacy);
  for (const V& bytes : {modern, legacy}) {
    StatusOr<GenericSetpoint> d = DecodeGenericSetpoint(FromBytes(bytes));
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    EXPECT_FLOAT_EQ(d->velocity.vx_mps, 1.0f);
    EXPECT_FLOAT_EQ(d->velocity.vy_mps, -0.5f);
    EXPECT_FLOAT_EQ(d->velocity.yawrate_dps, 10.0f);  // in the client's convention either way
  }
}

TEST(CrtpCommanderTest, HoverSetpoint) {
  HoverSetpoint sp;
  sp.vx_mps = 0.25f;  // 3E800000
  sp.z_m = 0.5f;      // 3F000000
  const V bytes = {0x7C, 0x0A, 0x00, 0x00, 0x80, 0x3E, 0x00, 0x00, 0x00,
                   0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x3F};
  EXPECT_EQ(Bytes(EncodeHover(sp, 10)), bytes);
  EXPECT_EQ(Bytes(EncodeHover(sp, 4))[1], 0x05);  // legacy hover id
  StatusOr<GenericSetpoint> d = DecodeGenericSetpoint(FromBytes(bytes));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->type, SetpointType::kHover);
  EXPECT_FLOAT_EQ(d->hover.vx_mps, 0.25f);
  EXPECT_FLOAT_EQ(d->hover.z_m, 0.5f);
}

TEST(CrtpCommanderTest, StopAndNotifySetpointsStop) {
  EXPECT_EQ(Bytes(EncodeStopSetpoint()), V({0x7C, 0x00}));
  EXPECT_EQ(Bytes(EncodeNotifySetpointsStop(100)), V({0x7D, 0x00, 0x64, 0x00, 0x00, 0x00}));
  StatusOr<uint32_t> ms =
      DecodeNotifySetpointsStop(FromBytes({0x7D, 0x00, 0x64, 0x00, 0x00, 0x00}));
  ASSERT_TRUE(ms.ok());
  EXPECT_EQ(*ms, 100u);
  EXPECT_EQ(DecodeGenericSetpoint(FromBytes({0x7C, 0x00}))->type, SetpointType::kStop);
  EXPECT_FALSE(DecodeGenericSetpoint(FromBytes({0x7C, 0x08, 0x00})).ok());  // wrong size
  EXPECT_FALSE(DecodeGenericSetpoint(FromBytes({0x7C, 0x03})).ok());        // CPPM: unsupported
}

TEST(CrtpCommanderTest, HighLevelTakeOffLandStop) {
  HlTakeOffLand cmd;
  cmd.height_m = 0.5f;    // 3F000000
  cmd.duration_s = 2.0f;  // 40000000
  const V takeoff = {0x8C, 0x07, 0x00, 0x00, 0x00, 0x00, 0x3F, 0x00,
                     0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40};
  EXPECT_EQ(Bytes(EncodeHlTakeOff(cmd)), takeoff);
  cmd.height_m = 0.0f;
  cmd.use_current_yaw = true;
  const V land = {0x8C, 0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                  0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x40};
  EXPECT_EQ(Bytes(EncodeHlLand(cmd)), land);
  EXPECT_EQ(Bytes(EncodeHlStop(0)), V({0x8C, 0x03, 0x00}));

  StatusOr<HlRequest> d = DecodeHlRequest(FromBytes(takeoff));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->command, HlCommand::kTakeOff2);
  EXPECT_FLOAT_EQ(d->take_off_land.height_m, 0.5f);
  EXPECT_FLOAT_EQ(d->take_off_land.duration_s, 2.0f);
  EXPECT_FALSE(d->take_off_land.use_current_yaw);
  EXPECT_TRUE(DecodeHlRequest(FromBytes(land))->take_off_land.use_current_yaw);
  EXPECT_EQ(DecodeHlRequest(FromBytes({0x8C, 0x03, 0x00}))->command, HlCommand::kStop);

  // Reply: the first 3 request bytes, then errno.
  const CrtpPacket reply = EncodeHlReply(FromBytes(takeoff), kErrnoBusy);
  EXPECT_EQ(Bytes(reply), V({0x80, 0x07, 0x00, 0x00, 0x10}));
  EXPECT_TRUE(IsHlReplyTo(reply, FromBytes(takeoff)));
  EXPECT_FALSE(IsHlReplyTo(reply, FromBytes(land)));
  EXPECT_EQ(HlReplyError(reply), 16);
}

TEST(CrtpPlatformTest, ProtocolVersionAndEcho) {
  EXPECT_EQ(Bytes(EncodeProtocolVersionRequest()), V({0xDD, 0x00}));
  // Reply [00, version int32 LE], header 13:1 without link bits.
  EXPECT_EQ(Bytes(EncodeProtocolVersionReply(10)), V({0xD1, 0x00, 0x0A, 0x00, 0x00, 0x00}));
  EXPECT_EQ(DecodeProtocolVersionReply(FromBytes({0xD1, 0x00, 0x0A, 0x00, 0x00, 0x00})), 10);
  EXPECT_FALSE(DecodeProtocolVersionReply(FromBytes({0xD1, 0x01, 0x0A})).has_value());
  // Echo ping [00, f64]: 1.0 = 3FF0000000000000.
  EXPECT_EQ(Bytes(EncodeEchoPing(1.0)),
            V({0xFC, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F}));
  EXPECT_EQ(DecodeEchoPing(FromBytes({0xF0, 0x00, 0, 0, 0, 0, 0, 0, 0xF0, 0x3F})), 1.0);
}

TEST(CrtpTocTest, RequestsAndReplies) {
  EXPECT_EQ(Bytes(EncodeTocInfoRequest(CrtpPort::kLog)), V({0x5C, 0x03}));
  EXPECT_EQ(Bytes(EncodeTocInfoRequest(CrtpPort::kParam)), V({0x2C, 0x03}));
  EXPECT_EQ(Bytes(EncodeTocItemRequest(CrtpPort::kLog, 0x0102)), V({0x5C, 0x02, 0x02, 0x01}));
  EXPECT_EQ(Bytes(EncodeTocItemRequest(CrtpPort::kParam, 7)), V({0x2C, 0x02, 0x07, 0x00}));

  // Log info: [03, count u16, crc u32, maxBlocks, maxOps].
  const V log_info = {0x50, 0x03, 0x2C, 0x01, 0xEF, 0xBE, 0xAD, 0xDE, 0x10, 0x80};
  StatusOr<TocInfo> info = DecodeTocInfo(CrtpPort::kLog, FromBytes(log_info));
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->count, 300);
  EXPECT_EQ(info->crc, 0xDEADBEEFu);
  EXPECT_EQ(info->max_blocks, 16);
  EXPECT_EQ(info->max_ops, 128);
  EXPECT_EQ(Bytes(EncodeTocInfo(CrtpPort::kLog, *info)), log_info);
  // Param info has no block limits.
  const V param_info = {0x20, 0x03, 0x05, 0x00, 0x78, 0x56, 0x34, 0x12};
  StatusOr<TocInfo> pinfo = DecodeTocInfo(CrtpPort::kParam, FromBytes(param_info));
  ASSERT_TRUE(pinfo.ok());
  EXPECT_EQ(pinfo->count, 5);
  EXPECT_EQ(pinfo->crc, 0x12345678u);
  EXPECT_EQ(Bytes(EncodeTocInfo(CrtpPort::kParam, *pinfo)), param_info);

  // Item: [02, id u16, type, group\0, name\0].
  const V item = {0x50, 0x02, 0x0C, 0x00, 0x02, 'r', 'a', 'n', 'g',
                  'e',  0,    'f',  'r',  'o',  'n', 't', 0};
  StatusOr<std::optional<TocItem>> d = DecodeTocItem(CrtpPort::kLog, FromBytes(item));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ASSERT_TRUE(d->has_value());
  EXPECT_EQ((*d)->id, 12);
  EXPECT_EQ((*d)->type_byte, 2);
  EXPECT_EQ((*d)->full_name(), "range.front");
  EXPECT_EQ(Bytes(*EncodeTocItem(CrtpPort::kLog, **d)), item);
  // Out of range: the single byte [02].
  StatusOr<std::optional<TocItem>> none = DecodeTocItem(CrtpPort::kLog, FromBytes({0x50, 0x02}));
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  EXPECT_FALSE(DecodeTocItem(CrtpPort::kLog, FromBytes({0x50, 0x02, 0x0C, 0x00, 0x02, 'r'})).ok());
  TocItem big{1, 7, std::string(20, 'g'), std::string(10, 'n')};
  EXPECT_FALSE(EncodeTocItem(CrtpPort::kLog, big).ok());  // 26 bytes of names is the limit
}

TEST(CrtpLogTest, BlockControl) {
  const std::vector<LogVariable> vars = {{LogType::kUint16, 0x0010}, {LogType::kFloat, 0x0123}};
  EXPECT_EQ(Bytes(*EncodeLogCreateBlock(1, vars)),
            V({0x5D, 0x06, 0x01, 0x02, 0x10, 0x00, 0x07, 0x23, 0x01}));
  EXPECT_EQ(Bytes(*EncodeLogAppendBlock(1, vars)),
            V({0x5D, 0x07, 0x01, 0x02, 0x10, 0x00, 0x07, 0x23, 0x01}));
  EXPECT_EQ(Bytes(EncodeLogStartBlock(1, LogPeriod10ms(100))), V({0x5D, 0x03, 0x01, 0x0A}));
  EXPECT_EQ(Bytes(EncodeLogStopBlock(1)), V({0x5D, 0x04, 0x01}));
  EXPECT_EQ(Bytes(EncodeLogDeleteBlock(1)), V({0x5D, 0x02, 0x01}));
  EXPECT_EQ(Bytes(EncodeLogReset()), V({0x5D, 0x05}));
  EXPECT_EQ(LogPeriod10ms(3), 1);
  EXPECT_EQ(LogPeriod10ms(50), 5);
  EXPECT_EQ(LogPeriod10ms(100000), 254);
  EXPECT_FALSE(EncodeLogCreateBlock(0, std::vector<LogVariable>(10)).ok());  // > 9 per packet
  EXPECT_TRUE(EncodeLogCreateBlock(0, std::vector<LogVariable>(9)).ok());

  StatusOr<LogControlRequest> req =
      DecodeLogControlRequest(FromBytes({0x5D, 0x06, 0x01, 0x72, 0x10, 0x00, 0x07, 0x23, 0x01}));
  ASSERT_TRUE(req.ok()) << req.status().ToString();
  EXPECT_EQ(req->command, LogCommand::kCreateBlockV2);
  ASSERT_EQ(req->variables.size(), 2u);
  EXPECT_EQ(req->variables[0].fetch_as, LogType::kUint16);  // high nibble (storage) ignored
  EXPECT_EQ(req->variables[1].var_id, 0x0123);
  EXPECT_EQ(DecodeLogControlRequest(FromBytes({0x5D, 0x03, 0x02, 0x0A}))->period_ms, 100);
  EXPECT_EQ(DecodeLogControlRequest(FromBytes({0x5D, 0x08, 0x02, 0x2C, 0x01}))->period_ms, 300);

  // Reply [cmd, block, errno].
  EXPECT_EQ(Bytes(EncodeLogControlReply({LogCommand::kCreateBlockV2, 1, kErrnoExists})),
            V({0x51, 0x06, 0x01, 0x11}));
  StatusOr<LogControlReply> reply = DecodeLogControlReply(FromBytes({0x51, 0x06, 0x01, 0x07}));
  ASSERT_TRUE(reply.ok());
  EXPECT_EQ(reply->error, kErrnoE2Big);
}

TEST(CrtpLogTest, DataPacketWithEveryType) {
  // [block 3][timestamp 0x123456 LE][u8 200][u16 1234][u32 70000][i8 -3][i16 -2][i32 -100000]
  // [float 1.5][fp16 2.5]
  const V bytes = {0x52, 0x03, 0x56, 0x34, 0x12, 0xC8, 0xD2, 0x04, 0x70, 0x11, 0x01, 0x00, 0xFD,
                   0xFE, 0xFF, 0x60, 0x79, 0xFE, 0xFF, 0x00, 0x00, 0xC0, 0x3F, 0x00, 0x41};
  StatusOr<LogData> d = DecodeLogData(FromBytes(bytes));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->block_id, 3);
  EXPECT_EQ(d->timestamp_ms, 0x123456u);
  const std::vector<LogType> types = {LogType::kUint8, LogType::kUint16, LogType::kUint32,
                                      LogType::kInt8,  LogType::kInt16,  LogType::kInt32,
                                      LogType::kFloat, LogType::kFp16};
  double values[8];
  ASSERT_OK(DecodeLogValues(types, d->values.data(), d->values_size, values));
  const double want[8] = {200, 1234, 70000, -3, -2, -100000, 1.5, 2.5};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(values[i], want[i]) << i;
  // A layout that does not match the byte count is corrupt, not garbage.
  EXPECT_FALSE(DecodeLogValues({LogType::kFloat}, d->values.data(), d->values_size, values).ok());

  // And back: the emulator's encoder writes the same bytes.
  LogData out;
  out.block_id = 3;
  out.timestamp_ms = 0x123456;
  for (int i = 0; i < 8; ++i) {
    out.values_size += EncodeLogValue(types[i], want[i], out.values.data() + out.values_size);
  }
  EXPECT_EQ(Bytes(*EncodeLogData(out)), bytes);
}

TEST(CrtpLogTest, HalfPrecision) {
  struct Case {
    float value;
    uint16_t half;
  };
  const Case cases[] = {{0.0f, 0x0000},          {1.0f, 0x3C00},          {-2.0f, 0xC000},
                        {2.5f, 0x4100},          {0.5f, 0x3800},          {65504.0f, 0x7BFF},
                        {5.9604645e-8f, 0x0001}, {6.1035156e-5f, 0x0400}, {3.7f, 0x4366}};
  for (const Case& c : cases) {
    EXPECT_EQ(FloatToHalf(c.value), c.half) << c.value;
    EXPECT_NEAR(HalfToFloat(c.half), c.value, std::fabs(c.value) * 1e-3f) << c.value;
  }
  EXPECT_EQ(FloatToHalf(1e6f), 0x7C00);
  EXPECT_TRUE(std::isinf(HalfToFloat(0x7C00)));
  EXPECT_TRUE(std::isnan(HalfToFloat(0x7E00)));
  EXPECT_EQ(FloatToHalf(1.0f + 1.0f / 2048.0f), 0x3C00);  // a tie rounds to even
}

TEST(CrtpParamTest, ReadWriteAndReplies) {
  EXPECT_EQ(Bytes(EncodeParamRead(5)), V({0x2D, 0x05, 0x00}));
  // u8 write: [id u16, value].
  EXPECT_EQ(Bytes(*EncodeParamWrite(4, 0x08, 1)), V({0x2E, 0x04, 0x00, 0x01}));
  // float write 0.5 = 3F000000.
  EXPECT_EQ(Bytes(*EncodeParamWrite(7, 0x06, 0.5)), V({0x2E, 0x07, 0x00, 0x00, 0x00, 0x00, 0x3F}));
  // u16 with flag bits in the type byte.
  EXPECT_EQ(Bytes(*EncodeParamWrite(0x0102, 0x29, 513)), V({0x2E, 0x02, 0x01, 0x01, 0x02}));
  EXPECT_FALSE(EncodeParamWrite(1, 0x04, 1).ok());  // no such type code

  // Read reply ok [id, 0, value] and not found [id, 2].
  StatusOr<ParamMessage> ok = DecodeParamReadReply(FromBytes({0x21, 0x05, 0x00, 0x00, 0x01}));
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->id, 5);
  EXPECT_EQ(ok->error, 0);
  EXPECT_EQ(*DecodeParamValue(0x48, ok->value.data(), ok->value_size), 1.0);
  StatusOr<ParamMessage> missing = DecodeParamReadReply(FromBytes({0x21, 0x05, 0x00, 0x02}));
  ASSERT_TRUE(missing.ok());
  EXPECT_EQ(missing->error, kErrnoNoEntry);
  EXPECT_EQ(Bytes(EncodeParamReadReply(*ok)), V({0x21, 0x05, 0x00, 0x00, 0x01}));
  EXPECT_EQ(Bytes(EncodeParamReadReply(*missing)), V({0x21, 0x05, 0x00, 0x02}));

  // Every type code: size and a value round trip.
  const uint8_t codes[] = {0x00, 0x01, 0x02, 0x03, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B};
  const size_t sizes[] = {1, 2, 4, 8, 2, 4, 8, 1, 2, 4, 8};
  for (size_t i = 0; i < sizeof(codes); ++i) {
    EXPECT_EQ(ParamTypeSize(codes[i]), sizes[i]) << int(codes[i]);
    uint8_t buf[8];
    const size_t n = EncodeParamValue(codes[i], 100, buf);
    EXPECT_EQ(*DecodeParamValue(codes[i], buf, n), 100.0) << int(codes[i]);
  }
  uint8_t buf[8];
  EncodeParamValue(0x08, 300, buf);  // u8 saturates
  EXPECT_EQ(buf[0], 255);
  EncodeParamValue(0x00, -300, buf);  // i8 saturates
  EXPECT_EQ(buf[0], 0x80);
}

TEST(CrtpLocalizationTest, ExternalPositionAndPose) {
  const V position = {0x6C, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x00, 0x3F};
  EXPECT_EQ(Bytes(EncodeExternalPosition({1.0f, 2.0f, 0.5f})), position);
  StatusOr<ExternalPosition> p = DecodeExternalPosition(FromBytes(position));
  ASSERT_TRUE(p.ok());
  EXPECT_FLOAT_EQ(p->y_m, 2.0f);

  ExternalPose pose;
  pose.x_m = 1.0f;
  const V pose_bytes = Bytes(EncodeExternalPose(pose));
  ASSERT_EQ(pose_bytes.size(), 30u);  // header + type + 7 floats
  EXPECT_EQ(pose_bytes[0], 0x6D);
  EXPECT_EQ(pose_bytes[1], 0x08);
  EXPECT_EQ(V(pose_bytes.begin() + 2, pose_bytes.begin() + 6), V({0x00, 0x00, 0x80, 0x3F}));
  EXPECT_EQ(V(pose_bytes.end() - 4, pose_bytes.end()), V({0x00, 0x00, 0x80, 0x3F}));  // qw = 1
  StatusOr<ExternalPose> d = DecodeExternalPose(FromBytes(pose_bytes));
  ASSERT_TRUE(d.ok());
  EXPECT_FLOAT_EQ(d->qw, 1.0f);
}

TEST(CrtpCommanderTest, GoToAsCflibSendsItPerProtocolVersion) {
  HlGoTo g;
  g.relative = true;
  g.linear = true;
  g.x_m = 1.0f;
  g.yaw_rad = 0.5f;
  g.duration_s = 2.0f;
  const CrtpPacket v2 = EncodeHlGoTo(g, 8);  // GO_TO_2: cmd, mask, relative, linear, 5 floats
  EXPECT_EQ(v2.header, 0x8C);
  EXPECT_EQ(v2.size, 24);
  EXPECT_EQ(v2.data[0], 12);
  StatusOr<HlRequest> r = DecodeHlRequest(v2);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->go_to.relative && r->go_to.linear);
  EXPECT_FLOAT_EQ(r->go_to.x_m, 1.0f);
  EXPECT_FLOAT_EQ(r->go_to.yaw_rad, 0.5f);
  EXPECT_FLOAT_EQ(r->go_to.duration_s, 2.0f);
  const CrtpPacket v1 = EncodeHlGoTo(g, 7);  // GO_TO: no "linear" byte
  EXPECT_EQ(v1.size, 23);
  EXPECT_EQ(v1.data[0], 4);
  r = DecodeHlRequest(v1);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->go_to.linear);
  EXPECT_FLOAT_EQ(r->go_to.duration_s, 2.0f);
}

TEST(CrtpCommanderTest, RpytAsCflibCloseLinkSendsIt) {
  // cflib's send_setpoint(0, 0, 0, 10000): 3:0 [roll f32, -pitch f32, yaw rate f32, thrust u16].
  StatusOr<RpytSetpoint> sp =
      DecodeRpyt(FromBytes({0x3C, 0, 0, 0, 0, 0, 0, 0, 0x80, 0, 0, 0, 0, 0x10, 0x27}));
  ASSERT_TRUE(sp.ok()) << sp.status().ToString();
  EXPECT_EQ(sp->thrust, 10000);
  EXPECT_FALSE(DecodeRpyt(FromBytes({0x3C, 0, 0})).ok());
}

TEST(CrtpSupervisorTest, PortNineAndTheLegacyHomes) {
  EXPECT_EQ(Bytes(EncodeSupervisorBitfieldRequest()), V({0x9C, 0x0C}));
  EXPECT_EQ(Bytes(EncodeSupervisorBitfieldReply(0x0119)), V({0x90, 0x8C, 0x19, 0x01}));
  EXPECT_EQ(DecodeSupervisorBitfieldReply(EncodeSupervisorBitfieldReply(0x0119)), 0x0119);
  EXPECT_EQ(Bytes(EncodeArmRequest(true, 12)), V({0x9D, 0x01, 0x01}));
  EXPECT_EQ(Bytes(EncodeArmRequest(false, 11)), V({0xDC, 0x01, 0x00}));  // 13:0 below 12
  EXPECT_EQ(Bytes(EncodeArmReply(true, false)), V({0x91, 0x81, 0x01, 0x00}));
  EXPECT_EQ(Bytes(EncodeEmergencyStop(12)), V({0x9D, 0x03}));
  EXPECT_EQ(Bytes(EncodeEmergencyStop(10)), V({0x6D, 0x03}));  // 6:1 below 12
  std::optional<SupervisorRequest> r = DecodeSupervisorRequest(EncodeArmRequest(false, 11));
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->legacy);
  EXPECT_FALSE(r->arg);
  r = DecodeSupervisorRequest(FromBytes({0x9C, 0x02}));  // ch 0 [02]: "is armed?" query
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->query);
  EXPECT_FALSE(DecodeSupervisorRequest(FromBytes({0xDC, 0x00, 0x01})).has_value());  // cont. wave
  EXPECT_FALSE(DecodeSupervisorRequest(FromBytes({0x6D, 0x08, 0, 0})).has_value());  // ext pose
}

}  // namespace
}  // namespace hw
