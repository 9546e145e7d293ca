// Job tokens and SHA-256: FIPS 180-2's own test vectors, a digest against coreutils'
// sha256sum on the same bytes, tokens that differ, and the digest comparison.
#include "server/jobs/job_token.h"

#include <cstdio>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "tests/testutil/temp_dir.h"

namespace server {
namespace {

TEST(Sha256Test, MatchesTheStandardsVectorsAndSha256sum) {
  EXPECT_EQ(Sha256Hex(std::string("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(std::string()),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  std::string bytes;
  for (int i = 0; i < 100000; ++i) bytes.push_back(static_cast<char>(i * 7 % 256));
  testutil::TempDir dir;
  const std::string path = dir.path() + "/blob";
  std::ofstream(path, std::ios::binary) << bytes;
  FILE* p = popen(("sha256sum " + path).c_str(), "r");
  ASSERT_NE(p, nullptr);
  char out[65] = {};
  ASSERT_EQ(fread(out, 1, 64, p), 64u);
  pclose(p);
  EXPECT_EQ(Sha256Hex(bytes), std::string(out));
}

TEST(JobTokenTest, TokensAreFreshHexAndDigestsCompareExactly) {
  std::set<std::string> seen;
  for (int i = 0; i < 100; ++i) {
    const std::string t = NewJobToken();
    EXPECT_EQ(t.size(), 64u);
    EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos);
    seen.insert(t);
  }
  EXPECT_EQ(seen.size(), 100u);
  const std::string d = Sha256Hex(std::string("token"));
  EXPECT_TRUE(SameDigest(d, Sha256Hex(std::string("token"))));
  EXPECT_FALSE(SameDigest(d, Sha256Hex(std::string("token "))));
  EXPECT_FALSE(SameDigest(d, d.substr(1)));
}

}  // namespace
}  // namespace server
