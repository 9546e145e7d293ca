#include "engine/rl/model.h"

#include <cstring>
#include <ctime>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "engine/rl/config_json.h"
#include "engine/rl/obs_history.h"
#include "rl/header_count.h"

namespace engine {
namespace {

using nlohmann::json;

constexpr char kModelMagic[8] = {'A', 'R', 'T', 'I', 'Q', 'N', 'M', 'D'};
constexpr size_t kMaxHeaderBytes = 1 << 20;

std::string NowUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm_utc{};
  gmtime_r(&now, &tm_utc);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm_utc);
  return buf;
}

json InfoToJson(const ModelInfo& info) {
  json j;
  j["format"] = "artiqn-model";
  j["format_version"] = kModelFormatVersion;
  j["algo"] = AlgoName(info.algo);
  j["net"] = {{"obs_dim", info.net.obs_dim},
              {"hidden", info.net.hidden},
              {"n_cos", info.net.n_cos},
              {"n_actions", info.net.n_actions}};
  j["preset"] = info.preset;
  j["seed"] = info.seed;
  j["frames"] = info.frames;
  j["episodes"] = info.episodes;
  j["wall_time_s"] = info.wall_time_s;
  j["build_rev"] = info.build_rev;
  j["created_utc"] = info.created_utc;
  j["k_policy"] = info.k_policy;
  j["rtv_levels"] = info.rtv_levels;
  if (info.selection) {
    j["selection"] = {{"heldout_success", info.selection->heldout_success},
                      {"heldout_seed", info.selection->heldout_seed},
                      {"heldout_episodes", info.selection->heldout_episodes},
                      {"final_frames", info.selection->final_frames}};
  }
  if (info.tuned_ewaf) {
    j["tuned_ewaf"] = {{"eta", ShortestDecimal(info.tuned_ewaf->eta)},
                       {"b", ShortestDecimal(info.tuned_ewaf->b)},
                       {"chosen_on", info.tuned_ewaf->chosen_on}};
  }
  json config =
      json::parse(info.train_config_json.empty() ? "{}" : info.train_config_json, nullptr, false);
  j["train_config"] = config.is_discarded() ? json::object() : config;
  return j;
}

StatusOr<ModelInfo> InfoFromJson(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return Status::Corrupt("model header is not a JSON object");
  constexpr uint64_t kIntMax = std::numeric_limits<int>::max();
  constexpr uint64_t kInt64Max = std::numeric_limits<int64_t>::max();
  constexpr uint64_t kUint64Max = std::numeric_limits<uint64_t>::max();
  try {
    ModelInfo info;
    const std::string algo = j.at("algo").get<std::string>();
    if (algo == "iqn") {
      info.algo = Algo::kIqn;
    } else if (algo == "dqn") {
      info.algo = Algo::kDqn;
    } else {
      return Status::Corrupt("model header: unknown algo \"" + algo + "\"");
    }
    const json& net = j.at("net");
    if (!net.is_object()) return Status::Corrupt("model header: net must be an object");
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(net, "model header: net.", "obs_dim", true, 0, kIntMax, &info.net.obs_dim));
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(net, "model header: net.", "hidden", true, 0, kIntMax, &info.net.hidden));
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(net, "model header: net.", "n_cos", true, 0, kIntMax, &info.net.n_cos));
    ENGINE_RETURN_IF_ERROR(ReadHeaderCount(net, "model header: net.", "n_actions", true, 0, kIntMax,
                                           &info.net.n_actions));
    if (Status s = info.net.Validate(); !s.ok())
      return Status::Corrupt("model header: net." + s.field() + " " + s.message());
    // The input is the last L observations (obs_history.h).
    if (info.net.obs_dim % kObsDim != 0 || info.net.obs_dim / kObsDim > kMaxObsHistory)
      return Status::Corrupt("model header: net.obs_dim must be " + std::to_string(kObsDim) +
                             " times a history length in [1, " + std::to_string(kMaxObsHistory) +
                             "]");
    info.preset = j.value("preset", "");
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(j, "model header: ", "seed", false, 0, kUint64Max, &info.seed));
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(j, "model header: ", "frames", false, 0, kInt64Max, &info.frames));
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(j, "model header: ", "episodes", false, 0, kInt64Max, &info.episodes));
    info.wall_time_s = j.value("wall_time_s", 0.0);
    info.build_rev = j.value("build_rev", "");
    info.created_utc = j.value("created_utc", "");
    // The pilot sizes its tau matrix from these: the training config's limits (config_json.cc),
    // and an even number of RTV levels (TrainConfig::Validate).
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(j, "model header: ", "k_policy", false, 1, 1024, &info.k_policy));
    ENGINE_RETURN_IF_ERROR(
        ReadHeaderCount(j, "model header: ", "rtv_levels", false, 2, 1024, &info.rtv_levels));
    if (info.rtv_levels % 2 != 0)
      return Status::Corrupt("model header: rtv_levels must be even, got " +
                             std::to_string(info.rtv_levels));
    if (j.contains("train_config")) info.train_config_json = j["train_config"].dump();
    if (j.contains("selection")) {
      const json& sel = j["selection"];
      if (!sel.is_object()) return Status::Corrupt("model header: selection must be an object");
      ModelSelection selection;
      selection.heldout_success = sel.at("heldout_success").get<double>();
      ENGINE_RETURN_IF_ERROR(ReadHeaderCount(sel, "model header: selection.", "heldout_seed", true,
                                             0, kUint64Max, &selection.heldout_seed));
      ENGINE_RETURN_IF_ERROR(ReadHeaderCount(sel, "model header: selection.", "heldout_episodes",
                                             true, 0, kIntMax, &selection.heldout_episodes));
      ENGINE_RETURN_IF_ERROR(ReadHeaderCount(sel, "model header: selection.", "final_frames", false,
                                             0, kInt64Max, &selection.final_frames));
      info.selection = selection;
    }
    if (j.contains("tuned_ewaf")) {
      const json& t = j["tuned_ewaf"];
      TunedEwaf tuned{t.at("eta").get<float>(), t.at("b").get<float>(), t.value("chosen_on", "")};
      if (Status s = ValidateTunedEwaf(tuned.eta, tuned.b); !s.ok())
        return Status::Corrupt("model header: tuned_ewaf." + s.field() + " " + s.message());
      info.tuned_ewaf = tuned;
    }
    return info;
  } catch (const json::exception& e) {
    return Status::Corrupt(std::string("model header: ") + e.what());
  }
}

}  // namespace

ParamList Model::Params() { return info.algo == Algo::kIqn ? iqn.Params() : dqn.Params(); }

std::vector<uint8_t> BuildContainer(const char magic[8], const std::string& header_json,
                                    const std::vector<uint8_t>& payload) {
  ByteWriter w;
  w.Raw(magic, 8);
  w.U32(kModelFormatVersion);
  w.U32(static_cast<uint32_t>(header_json.size()));
  w.Raw(header_json.data(), header_json.size());
  w.U64(payload.size());
  w.Raw(payload.data(), payload.size());
  w.U32(Crc32(w.bytes().data(), w.bytes().size()));
  return std::move(w.bytes());
}

StatusOr<Container> ParseContainer(const char magic[8], const std::string& what,
                                   const std::vector<uint8_t>& bytes) {
  if (bytes.size() < 8 + 4 + 4 + 8 + 4)
    return Status::Corrupt(what + " is truncated (" + std::to_string(bytes.size()) + " bytes)");
  if (std::memcmp(bytes.data(), magic, 8) != 0)
    return Status::Corrupt("not an artiqn " + what + " (wrong magic bytes)");
  ByteReader r(bytes.data(), bytes.size());
  char skip[8];
  r.Raw(skip, 8);
  const uint32_t version = r.U32();
  if (version != kModelFormatVersion)
    return Status::Corrupt(what + " format version " + std::to_string(version) +
                           " is not supported (this build reads " +
                           std::to_string(kModelFormatVersion) + ")");
  const uint32_t header_len = r.U32();
  if (header_len > kMaxHeaderBytes || header_len > r.remaining())
    return Status::Corrupt(what + " is truncated or corrupt (header length)");
  Container c;
  c.header_json.resize(header_len);
  r.Raw(c.header_json.data(), header_len);
  const uint64_t payload_len = r.U64();
  if (!r.ok() || payload_len > r.remaining() || r.remaining() - payload_len != 4)
    return Status::Corrupt(what + " is truncated or has trailing bytes (payload length)");
  c.payload.resize(payload_len);
  r.Raw(c.payload.data(), payload_len);
  const size_t body = r.position();
  const uint32_t stored_crc = r.U32();
  if (!r.ok()) return Status::Corrupt(what + " is truncated (checksum)");
  if (Crc32(bytes.data(), body) != stored_crc)
    return Status::Corrupt(what + " failed its checksum (corrupt file)");
  return c;
}

std::vector<uint8_t> SerializeModel(Model* model) {
  if (model->info.created_utc.empty()) model->info.created_utc = NowUtc();
  ByteWriter payload;
  std::vector<float> flat;
  for (const ParamSpan& p : model->Params()) flat.insert(flat.end(), p.value, p.value + p.size);
  payload.Floats(flat.data(), flat.size());
  return BuildContainer(kModelMagic, InfoToJson(model->info).dump(), payload.bytes());
}

StatusOr<ModelInfo> ReadModelInfo(const std::vector<uint8_t>& bytes) {
  StatusOr<Container> c = ParseContainer(kModelMagic, "model file", bytes);
  if (!c.ok()) return c.status();
  return InfoFromJson(c->header_json);
}

StatusOr<Model> ParseModel(const std::vector<uint8_t>& bytes) {
  StatusOr<Container> c = ParseContainer(kModelMagic, "model file", bytes);
  if (!c.ok()) return c.status();
  StatusOr<ModelInfo> info = InfoFromJson(c->header_json);
  if (!info.ok()) return info.status();
  Model model;
  model.info = *info;
  if (model.info.algo == Algo::kIqn) {
    model.iqn = IqnNet(model.info.net);
  } else {
    model.dqn = DqnNet(model.info.net);
  }
  const ParamList params = model.Params();
  ByteReader r(c->payload.data(), c->payload.size());
  const uint64_t count = r.U64();
  if (!r.ok() || count != static_cast<uint64_t>(ParamCount(params)))
    return Status::Corrupt("model weights do not match the header's architecture (" +
                           std::to_string(count) + " floats, expected " +
                           std::to_string(ParamCount(params)) + ")");
  for (const ParamSpan& p : params) r.Raw(p.value, static_cast<size_t>(p.size) * sizeof(float));
  if (!r.ok() || r.remaining() != 0) return Status::Corrupt("model weights are truncated");
  return model;
}

Status SaveModel(Model* model, const std::string& path) {
  return WriteFileAtomic(path, SerializeModel(model));
}

StatusOr<Model> LoadModel(const std::string& path) {
  StatusOr<std::vector<uint8_t>> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  StatusOr<Model> model = ParseModel(*bytes);
  if (!model.ok()) {
    const Status& s = model.status();
    return Status::Corrupt(path + ": " + s.message());
  }
  return model;
}

PilotConfig DefaultPilotConfig(const ModelInfo& info) {
  PilotConfig pc;
  pc.k_policy = info.k_policy;
  pc.rtv_levels = info.rtv_levels;
  // The lab preset trains on the reference's environment with its formulas.
  if (info.preset == "reference" || info.preset == "lab") {
    pc.rtv_formula = RtvFormula::kReference;
    pc.ewaf.variant = EwafVariant::kReference;
    pc.ewaf.eta = 2.0f;
  }
  if (info.tuned_ewaf) {
    pc.ewaf.eta = info.tuned_ewaf->eta;
    pc.ewaf.b = info.tuned_ewaf->b;
  }
  pc.v_max_mps = TrainingEnvConfig(info).v_max_mps;
  return pc;
}

EnvConfig TrainingEnvConfig(const ModelInfo& info) {
  if (!info.train_config_json.empty()) {
    StatusOr<TrainConfig> config = TrainConfigFromJson(info.train_config_json);
    if (config.ok()) return config->env;
  }
  StatusOr<EnvConfig> preset = EnvPreset(info.preset);
  return preset.ok() ? *preset : PresetPaper();
}

Status ValidateTunedEwaf(float eta, float b) {
  EwafConfig ewaf;
  ewaf.eta = eta;
  ewaf.b = b;
  return ewaf.Validate();
}

std::string ModelHeaderJson(const ModelInfo& info, int indent) {
  return InfoToJson(info).dump(indent);
}

}  // namespace engine
