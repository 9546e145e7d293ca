#include <cctype>
#include <vector>

#include "hw/radio_link.h"

namespace hw {
namespace {

Status BadUri(const std::string& uri, const std::string& why) {
  return Status::InvalidArgument(
      "uri", "'" + uri + "': " + why + " (expected radio://DONGLE/CHANNEL/RATE/ADDRESS, e.g. " +
                 "radio://0/80/2M/E7E7E7E7E7)");
}

bool AllDigits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

}  // namespace

StatusOr<RadioUri> ParseRadioUri(const std::string& uri) {
  const std::string scheme = "radio://";
  if (uri.compare(0, scheme.size(), scheme) != 0) return BadUri(uri, "not a radio:// URI");
  std::string rest = uri.substr(scheme.size());
  std::string query;
  if (const size_t q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t slash = rest.find('/', start);
    parts.push_back(rest.substr(start, slash - start));
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  if (!parts.empty() && parts.back().empty() && parts.size() > 1) parts.pop_back();  // "radio://0/"
  if (parts.size() > 4) return BadUri(uri, "too many parts");
  RadioUri out;
  if (parts[0].empty()) return BadUri(uri, "missing dongle index or serial");
  out.dongle = parts[0];
  if (parts.size() > 1) {
    if (!AllDigits(parts[1]) || parts[1].size() > 3) return BadUri(uri, "channel must be 0..125");
    out.channel = std::stoi(parts[1]);
    if (out.channel > 125) return BadUri(uri, "channel must be 0..125");
  }
  if (parts.size() > 2) {
    std::string rate = parts[2];
    for (char& c : rate) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (rate == "250K") {
      out.data_rate = 0;
    } else if (rate == "1M") {
      out.data_rate = 1;
    } else if (rate == "2M") {
      out.data_rate = 2;
    } else {
      return BadUri(uri, "data rate must be 250K, 1M or 2M");
    }
  }
  if (parts.size() > 3) {
    const std::string& hex = parts[3];
    if (hex.empty() || hex.size() > 10 ||
        hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
      return BadUri(uri, "address must be up to 10 hex digits");
    }
    const std::string padded = std::string(10 - hex.size(), '0') + hex;
    for (size_t i = 0; i < 5; ++i) {
      out.address[i] = static_cast<uint8_t>(std::stoul(padded.substr(2 * i, 2), nullptr, 16));
    }
  }
  if (!query.empty()) {
    const std::string key = "rate_limit=";
    if (query.compare(0, key.size(), key) != 0 || !AllDigits(query.substr(key.size())) ||
        query.size() - key.size() > 6) {
      return BadUri(uri, "the only option is rate_limit=N (transactions per second)");
    }
    out.rate_limit_hz = std::stoi(query.substr(key.size()));
  }
  return out;
}

}  // namespace hw
