// FakeFirmware's parameter service (port 2): TOC, read, write (with the effects some params
// have on the flight) and the misc channel's set-by-name and default value.
#include <cstring>
#include <string>

#include "fake_firmware.h"
#include "hw/crtp_param.h"
#include "hw/crtp_toc.h"

namespace hw {
namespace {

constexpr uint8_t kMiscChannel = 3;
constexpr uint8_t kMiscSetByName = 0x00;
constexpr uint8_t kMiscGetDefaultValue = 0x06;    // [06, id] -> [06, id, value]
constexpr uint8_t kMiscGetDefaultValueV2 = 0x08;  // [08, id] -> [08, id, status, value]
constexpr uint8_t kErrnoAccess = 13;              // EACCES: read-only
constexpr uint8_t kErrnoInvalid = 22;             // EINVAL: wrong type

}  // namespace

void FakeFirmware::HandleParam(const CrtpPacket& in, std::vector<CrtpPacket>* out) {
  if (in.channel() == 0) {
    if (in.size == 1 && in.data[0] == 0x03) {
      TocInfo info;
      info.count = static_cast<uint16_t>(params_.size());
      info.crc = param_crc_;
      out->push_back(EncodeTocInfo(CrtpPort::kParam, info));
    } else if (in.size == 3 && in.data[0] == 0x02) {
      const uint16_t id = static_cast<uint16_t>(in.data[1] | (in.data[2] << 8));
      if (id >= params_.size()) {
        out->push_back(EncodeTocItemOutOfRange(CrtpPort::kParam));
        return;
      }
      const ParamVar& p = params_[id];
      StatusOr<CrtpPacket> item =
          EncodeTocItem(CrtpPort::kParam, {id, p.type_byte, p.group, p.name});
      if (item.ok()) out->push_back(*item);
    }
    return;
  }
  if (in.channel() == 1 && in.size == 2) {  // read
    ParamMessage reply;
    reply.id = static_cast<uint16_t>(in.data[0] | (in.data[1] << 8));
    if (reply.id >= params_.size()) {
      reply.error = kErrnoNoEntry;
    } else {
      const ParamVar& p = params_[reply.id];
      reply.value_size = EncodeParamValue(p.type_byte, p.value, reply.value.data());
    }
    out->push_back(EncodeParamReadReply(reply));
    return;
  }
  if (in.channel() == 2) {  // write
    StatusOr<ParamMessage> w = DecodeParamWrite(in);
    if (!w.ok()) return;
    if (w->id >= params_.size()) {
      ParamMessage reply;
      reply.id = w->id;
      reply.error = kErrnoNoEntry;
      out->push_back(EncodeParamWriteReply(reply));
      return;
    }
    ParamVar& p = params_[w->id];
    if ((p.type_byte & kParamReadOnly) != 0) return;  // the firmware says nothing
    StatusOr<double> value = DecodeParamValue(p.type_byte, w->value.data(), w->value_size);
    if (!value.ok()) return;
    HandleParamWrite(&p, *value);
    out->push_back(EncodeParamWriteReply(*w));  // echo
    return;
  }
  if (in.channel() == kMiscChannel) HandleParamMisc(in, out);
}

void FakeFirmware::HandleParamWrite(ParamVar* p, double value) {
  p->value = value;
  if (p->group == "kalman" && p->name == "resetEstimation" && value != 0.0) {
    origin_x_m_ = flight_.x();  // the estimate restarts at (0, 0) where the drone is now
    origin_y_m_ = flight_.y();
    ++estimator_resets_;
  }
  if (p->group == "stabilizer" && p->name == "stop" && value != 0.0) flight_.EmergencyStop();
}

void FakeFirmware::HandleParamMisc(const CrtpPacket& in, std::vector<CrtpPacket>* out) {
  if (in.size < 1) return;
  const uint8_t cmd = in.data[0];
  CrtpPacket reply;
  reply.header = CrtpHeader(CrtpPort::kParam, kMiscChannel, 0);
  if (cmd == kMiscSetByName) {
    // [00, group\0, name\0, type, value] -> [00, group\0, name\0, errno]
    const char* text = reinterpret_cast<const char*>(in.data.data() + 1);
    const size_t max = in.size - 1u;
    const size_t group_len = strnlen(text, max);
    if (group_len + 1 >= max) return;
    const size_t name_len = strnlen(text + group_len + 1, max - group_len - 1);
    const size_t names = group_len + 1 + name_len + 1;  // both with their zeros
    if (names + 1 > max) return;
    const std::string group(text, group_len), name(text + group_len + 1, name_len);
    const uint8_t type = in.data[1 + names];
    const uint8_t* value = in.data.data() + 2 + names;
    const size_t value_size = in.size - 2u - names;
    uint8_t error = kErrnoOk;
    ParamVar* p = FindParam(group, name);
    if (p == nullptr) {
      error = kErrnoNoEntry;
    } else if ((p->type_byte & kParamReadOnly) != 0) {
      error = kErrnoAccess;
    } else if ((type & kParamTypeMask) != (p->type_byte & kParamTypeMask)) {
      error = kErrnoInvalid;
    } else {
      StatusOr<double> v = DecodeParamValue(p->type_byte, value, value_size);
      if (!v.ok()) {
        error = kErrnoInvalid;
      } else {
        HandleParamWrite(p, *v);
      }
    }
    std::memcpy(reply.data.data(), in.data.data(), 1 + names);
    reply.data[1 + names] = error;
    reply.size = static_cast<uint8_t>(names + 2);
    out->push_back(reply);
    return;
  }
  if ((cmd == kMiscGetDefaultValue || cmd == kMiscGetDefaultValueV2) && in.size == 3) {
    const uint16_t id = static_cast<uint16_t>(in.data[1] | (in.data[2] << 8));
    reply.data[0] = cmd;
    reply.data[1] = in.data[1];
    reply.data[2] = in.data[2];
    size_t n = 3;
    if (id >= params_.size()) {
      reply.data[n++] = kErrnoNoEntry;
    } else {
      if (cmd == kMiscGetDefaultValueV2) reply.data[n++] = kErrnoOk;  // the status byte
      const ParamVar& p = params_[id];
      n += EncodeParamValue(p.type_byte, p.default_value, reply.data.data() + n);
    }
    reply.size = static_cast<uint8_t>(n);
    out->push_back(reply);
  }
  // Extended types and persistent storage: no param here has the extended bit, so cflib never
  // asks.
}

}  // namespace hw
