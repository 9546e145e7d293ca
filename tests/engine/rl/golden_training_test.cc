// Golden weights: a tiny IQN and a tiny DQN training with a fixed seed, whose final weights are
// hashed (CRC-32 of the float32 weights as a model file stores them, little-endian, in Params()
// order) and compared with a recorded value. Every numeric step of a training (environment,
// replay, acting, nets, loss, clipping, Adam) feeds the weights, so a change that moves any number
// fails here in the commit that made it, rather than turning up later as a retrained model that
// behaves differently.
//
// Float results depend on how the build computes them, not only on the code: the compiler
// contracts a * b + c into one FMA where the target has it, and Eigen's kernels follow the SIMD
// width. So a golden belongs to a build signature (compiler, Eigen, instruction set, and for a
// build without FMA whether the CPU has it). A build whose signature has no golden skips,
// printing its hashes: never a silent pass.
//
// To record or update a golden (a new build signature, or a numeric change that is intended):
// run `golden_training_test`, copy the printed signature and hashes into kGoldens, and say in the
// commit why the numbers moved. A failure nobody can explain is a bug to find, not a golden to
// update.
#include <cstdint>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "engine/blob.h"
#include "engine/rl/trainer.h"
#include "tests/engine/rl/tiny_config.h"

#define GOLDEN_STR2(x) #x
#define GOLDEN_STR(x) GOLDEN_STR2(x)

namespace engine {
namespace {

// What decides the float results besides the source: see the top of the file.
std::string BuildSignature() {
#if defined(__clang__)
  std::string s = "clang-" GOLDEN_STR(__clang_major__);
#elif defined(__GNUC__)
  std::string s = "gcc-" GOLDEN_STR(__GNUC__);
#else
  std::string s = "unknown-compiler";
#endif
  s += " eigen-" GOLDEN_STR(EIGEN_WORLD_VERSION) "." GOLDEN_STR(EIGEN_MAJOR_VERSION) "." GOLDEN_STR(
      EIGEN_MINOR_VERSION);
#if defined(__AVX512F__)
  s += " avx512f";
#elif defined(__AVX2__)
  s += " avx2";
#elif defined(__AVX__)
  s += " avx";
#elif defined(__x86_64__)
  s += " x86-64";
#elif defined(__aarch64__)
  s += " aarch64";
#else
  s += " other-isa";
#endif
#if defined(__FMA__)
  s += "+fma";
#elif defined(__x86_64__)
  // A build without FMA still calls glibc's libm, which picks FMA versions of its functions at
  // run time on CPUs that have it.
  if (__builtin_cpu_supports("fma")) s += " cpu-fma";
#endif
  return s;
}

struct Golden {
  const char* signature;
  uint32_t iqn_crc;
  uint32_t dqn_crc;
};

// One row per build signature that has been recorded (see the top of the file for how).
constexpr Golden kGoldens[] = {
    {"gcc-12 eigen-3.4.0 avx2+fma", 0x21000d95u, 0xdd48135eu},
    {"gcc-12 eigen-3.4.0 avx512f+fma", 0x750a7afeu, 0x48c33973u},
    {"gcc-12 eigen-3.4.0 x86-64 cpu-fma", 0x14439095u, 0x2b9c8e4eu},  // ARTIQN_NATIVE=OFF
};

// The training behind the goldens: long enough that hundreds of learning steps run (the replay
// holds a batch after 8 frames), short enough to take a moment.
TrainConfig GoldenConfig(Algo algo) {
  TrainConfig c = TinyTrainConfig(/*seed=*/3);
  c.algo = algo;
  c.frames = 400;
  return c;
}

uint32_t WeightsCrc(const Model& model) {
  Model copy = model;
  ByteWriter w;
  for (const ParamSpan& p : copy.Params())
    for (int64_t i = 0; i < p.size; ++i) w.F32(p.value[i]);
  return Crc32(w.bytes().data(), w.bytes().size());
}

uint32_t TrainedCrc(Algo algo, uint32_t* untrained_crc) {
  StatusOr<std::unique_ptr<Trainer>> t = Trainer::Create(GoldenConfig(algo));
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  if (!t.ok()) return 0;
  *untrained_crc = WeightsCrc((*t)->ExportModel());
  const Status run = (*t)->Run(TrainCallbacks{});
  EXPECT_TRUE(run.ok()) << run.ToString();
  EXPECT_EQ((*t)->frames(), GoldenConfig(algo).frames);
  return WeightsCrc((*t)->ExportModel());
}

std::string Hex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%08xu", v);
  return buf;
}

TEST(GoldenTraining, TinyIqnAndDqnTrainToTheRecordedWeights) {
  uint32_t iqn_init = 0, dqn_init = 0;
  const uint32_t iqn = TrainedCrc(Algo::kIqn, &iqn_init);
  const uint32_t dqn = TrainedCrc(Algo::kDqn, &dqn_init);
  // Learning must have moved the weights, or the goldens would pin only the initialisation.
  EXPECT_NE(iqn, iqn_init);
  EXPECT_NE(dqn, dqn_init);

  const std::string signature = BuildSignature();
  const std::string row = "{\"" + signature + "\", " + Hex(iqn) + ", " + Hex(dqn) + "},";
  for (const Golden& g : kGoldens) {
    if (signature != g.signature) continue;
    EXPECT_EQ(Hex(iqn), Hex(g.iqn_crc)) << "IQN weights moved. If the change is intended, update "
                                        << "kGoldens in " << __FILE__ << " to:\n    " << row;
    EXPECT_EQ(Hex(dqn), Hex(g.dqn_crc)) << "DQN weights moved. If the change is intended, update "
                                        << "kGoldens in " << __FILE__ << " to:\n    " << row;
    return;
  }
  GTEST_SKIP() << "no golden recorded for the build signature \"" << signature
               << "\". To record it, add this row to kGoldens in " << __FILE__ << ":\n    " << row;
}

}  // namespace
}  // namespace engine
