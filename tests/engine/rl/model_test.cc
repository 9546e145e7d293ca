#include "engine/rl/model.h"

#include <cstdint>
#include <cstdio>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/blob.h"

namespace engine {
namespace {

Model TinyIqnModel(uint64_t seed) {
  NetSpec spec;
  spec.hidden = 16;
  spec.n_cos = 8;
  Model m;
  m.info.algo = Algo::kIqn;
  m.info.net = spec;
  m.info.seed = seed;
  m.info.frames = 1234;
  m.info.preset = "paper";
  m.info.train_config_json = R"({"frames": 1234})";
  m.iqn = IqnNet(spec);
  Rng rng(seed);
  m.iqn.Init(&rng);
  return m;
}

std::vector<float> Flatten(Model* m) {
  std::vector<float> out;
  for (const ParamSpan& p : m->Params()) out.insert(out.end(), p.value, p.value + p.size);
  return out;
}

TEST(ModelFile, RoundTripKeepsHeaderAndWeights) {
  Model m = TinyIqnModel(3);
  const std::vector<uint8_t> bytes = SerializeModel(&m);
  StatusOr<Model> back = ParseModel(bytes);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->info.algo, Algo::kIqn);
  EXPECT_EQ(back->info.net.hidden, 16);
  EXPECT_EQ(back->info.seed, 3u);
  EXPECT_EQ(back->info.frames, 1234);
  EXPECT_FALSE(back->info.created_utc.empty());
  EXPECT_EQ(Flatten(&m), Flatten(&back.value()));
}

// A memory model (obs_history 3) and the best-check selection survive the file; an input width
// that is not a whole number of observations is refused.
TEST(ModelFile, KeepsHistoryWidthAndSelectionAndRefusesPartialObservations) {
  NetSpec spec;
  spec.hidden = 16;
  spec.n_cos = 8;
  spec.obs_dim = 3 * kObsDim;
  Model m;
  m.info.net = spec;
  m.info.selection = ModelSelection{0.62, 4242, 50, 200000};
  m.iqn = IqnNet(spec);
  Rng rng(9);
  m.iqn.Init(&rng);
  StatusOr<Model> back = ParseModel(SerializeModel(&m));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->info.net.obs_dim, 21);
  ASSERT_TRUE(back->info.selection.has_value());
  EXPECT_EQ(back->info.selection->heldout_success, 0.62);
  EXPECT_EQ(back->info.selection->heldout_seed, 4242u);
  EXPECT_EQ(back->info.selection->heldout_episodes, 50);
  EXPECT_EQ(back->info.selection->final_frames, 200000);
  EXPECT_EQ(Flatten(&m), Flatten(&back.value()));

  spec.obs_dim = 10;
  Model odd;
  odd.info.net = spec;
  odd.iqn = IqnNet(spec);
  odd.iqn.Init(&rng);
  StatusOr<Model> refused = ParseModel(SerializeModel(&odd));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kCorrupt);
  EXPECT_NE(refused.status().message().find("net.obs_dim"), std::string::npos);
}

TEST(ModelFile, SaveAndLoadThroughAFile) {
  Model m = TinyIqnModel(4);
  const std::string path = testing::TempDir() + "/model_test.model";
  ASSERT_TRUE(SaveModel(&m, path).ok());
  StatusOr<Model> back = LoadModel(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(Flatten(&m), Flatten(&back.value()));
  std::remove(path.c_str());
  EXPECT_EQ(LoadModel(path).status().code(), StatusCode::kNotFound);
}

TEST(ModelFile, RefusesTruncatedCorruptAndForeignFiles) {
  Model m = TinyIqnModel(5);
  const std::vector<uint8_t> good = SerializeModel(&m);

  std::vector<uint8_t> truncated(good.begin(), good.begin() + static_cast<long>(good.size() / 2));
  StatusOr<Model> t = ParseModel(truncated);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.status().code(), StatusCode::kCorrupt);
  EXPECT_NE(t.status().message().find("truncated"), std::string::npos) << t.status().message();

  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;  // one bit inside the weights
  StatusOr<Model> c = ParseModel(flipped);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("checksum"), std::string::npos) << c.status().message();

  std::vector<uint8_t> foreign = {'P', 'K', 3,  4,  0,  0,  0,  0,  1,  2,  3,  4,  5,  6,  7,
                                  8,   9,   10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22};
  StatusOr<Model> f = ParseModel(foreign);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("magic"), std::string::npos) << f.status().message();

  EXPECT_FALSE(ParseModel({}).ok());
}

TEST(ModelFile, RefusesWeightsThatDoNotMatchTheHeader) {
  Model m = TinyIqnModel(6);
  std::vector<uint8_t> bytes = SerializeModel(&m);
  // Rebuild the container with a header claiming a wider net but the same weights.
  StatusOr<Container> c = ParseContainer("ARTIQNMD", "model file", bytes);
  ASSERT_TRUE(c.ok());
  std::string header = c->header_json;
  const size_t pos = header.find("\"hidden\":16");
  ASSERT_NE(pos, std::string::npos);
  header.replace(pos, 11, "\"hidden\":32");
  StatusOr<Model> r = ParseModel(BuildContainer("ARTIQNMD", header, c->payload));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("architecture"), std::string::npos) << r.status().message();
}

// The header's integers are read as integers in their range, never cast from any number: a
// double beyond an int's range was undefined behaviour, and a K or an RTV level count the pilot
// cannot size its matrices with reached it (tests/fuzz/corpus/model_file_fuzz/regression-*).
TEST(ModelFile, RefusesHeaderIntegersOutOfTheirRange) {
  Model m = TinyIqnModel(7);
  StatusOr<Container> c = ParseContainer("ARTIQNMD", "model file", SerializeModel(&m));
  ASSERT_TRUE(c.ok());
  const nlohmann::json good = nlohmann::json::parse(c->header_json);
  struct Bad {
    const char* pointer;  // JSON pointer into the header
    nlohmann::json value;
    const char* field;
  };
  const Bad bad[] = {
      {"/net/obs_dim", 1e20, "net.obs_dim"},
      {"/net/hidden", 16.5, "net.hidden"},
      {"/seed", 1e30, "seed"},
      {"/frames", -1, "frames"},
      {"/k_policy", 0, "k_policy"},
      {"/k_policy", -3, "k_policy"},
      {"/k_policy", 100000000, "k_policy"},
      {"/rtv_levels", 0, "rtv_levels"},
      {"/rtv_levels", 3, "rtv_levels"},
      {"/episodes", "12", "episodes"},
  };
  for (const Bad& b : bad) {
    nlohmann::json header = good;
    header[nlohmann::json::json_pointer(b.pointer)] = b.value;
    StatusOr<Model> r = ParseModel(BuildContainer("ARTIQNMD", header.dump(), c->payload));
    ASSERT_FALSE(r.ok()) << b.pointer << " = " << b.value.dump();
    EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
    EXPECT_NE(r.status().message().find(b.field), std::string::npos) << r.status().message();
  }
  // Absent optional counts keep their defaults; the largest seed still reads.
  nlohmann::json header = good;
  header.erase("k_policy");
  header["seed"] = UINT64_MAX;
  StatusOr<ModelInfo> info = ReadModelInfo(BuildContainer("ARTIQNMD", header.dump(), c->payload));
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->k_policy, 64);
  EXPECT_EQ(info->seed, UINT64_MAX);
}

// A container may hold no payload at all (reading it must not copy into an empty vector's
// null data(): tests/fuzz/corpus/model_file_fuzz/regression-empty-payload).
TEST(ModelFile, AContainerWithoutPayloadReadsBackEmpty) {
  StatusOr<Container> c =
      ParseContainer("ARTIQNMD", "model file", BuildContainer("ARTIQNMD", "", {}));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->header_json.empty());
  EXPECT_TRUE(c->payload.empty());
  EXPECT_FALSE(ParseModel(BuildContainer("ARTIQNMD", "", {})).ok());
}

TEST(ModelFile, DefaultPilotConfigFollowsThePreset) {
  ModelInfo info;
  info.preset = "reference";
  info.k_policy = 32;
  const PilotConfig pc = DefaultPilotConfig(info);
  EXPECT_EQ(pc.k_policy, 32);
  EXPECT_EQ(pc.ewaf.variant, EwafVariant::kReference);
  EXPECT_EQ(pc.rtv_formula, RtvFormula::kReference);
  info.preset = "paper";
  EXPECT_EQ(DefaultPilotConfig(info).ewaf.variant, EwafVariant::kPaper);
  EXPECT_FLOAT_EQ(DefaultPilotConfig(info).ewaf.eta, 0.5f);
}

TEST(ModelFile, ATunedEwafTravelsInTheHeaderAndBecomesTheDefault) {
  Model m = TinyIqnModel(7);
  m.info.preset = "reference";
  EXPECT_FLOAT_EQ(DefaultPilotConfig(m.info).ewaf.eta, 2.0f);  // published: the reference's 2
  m.info.tuned_ewaf = TunedEwaf{0.25f, 4.0f, "suite 7, checked on 11"};
  StatusOr<Model> back = ParseModel(SerializeModel(&m));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_TRUE(back->info.tuned_ewaf.has_value());
  EXPECT_EQ(back->info.tuned_ewaf->chosen_on, "suite 7, checked on 11");
  const PilotConfig pc = DefaultPilotConfig(back->info);
  EXPECT_EQ(pc.ewaf.variant, EwafVariant::kReference);  // the variant stays the preset's
  EXPECT_FLOAT_EQ(pc.ewaf.eta, 0.25f);
  EXPECT_FLOAT_EQ(pc.ewaf.b, 4.0f);

  m.info.tuned_ewaf.reset();  // untuned models carry no such key
  StatusOr<Model> plain = ParseModel(SerializeModel(&m));
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->info.tuned_ewaf.has_value());
}

TEST(ModelFile, RefusesATunedEwafOutOfRange) {
  Model m = TinyIqnModel(8);
  m.info.tuned_ewaf = TunedEwaf{0.0f, 9.0f, ""};  // eta 0 would freeze alpha
  StatusOr<Model> r = ParseModel(SerializeModel(&m));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kCorrupt);
  EXPECT_NE(r.status().message().find("tuned_ewaf.eta"), std::string::npos) << r.status().message();
  EXPECT_EQ(ValidateTunedEwaf(0.5f, -1.0f).field(), "b");
  EXPECT_TRUE(ValidateTunedEwaf(0.5f, 9.0f).ok());
}

}  // namespace
}  // namespace engine
