// The scenario library's store: names checked and unique, maps kept byte for byte, rename and
// replace in one step, and refusals that name the field and change nothing.
#include "server/store/scenario_store.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::StatusCode;
using testing_util::OpenMigrated;
using testing_util::TempDir;

const char* kMap = R"({"start": [0, -3], "goal": [0, 3], "obstacles": []})";
const char* kOtherMap =
    R"({"start": [1, -3], "goal": [0, 3], "obstacles": [{"type": "rect", "center": [0, 0], "size": [1, 1]}]})";

class ScenarioStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = OpenMigrated(dir_.File("s.db"));
    ASSERT_NE(db_, nullptr);
    store_ = std::make_unique<ScenarioStore>(db_.get());
  }
  TempDir dir_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<ScenarioStore> store_;
};

TEST_F(ScenarioStoreTest, CreateGetListKeepTheMapAsWritten) {
  auto b = store_->Create("corridor-b", kOtherMap);
  ASSERT_OK(b.status());
  auto a = store_->Create("alley.1", kMap);
  ASSERT_OK(a.status());
  EXPECT_EQ(store_->Get("corridor-b")->map_json, kOtherMap);
  EXPECT_FALSE(a->created_at.empty());
  auto list = store_->List();
  ASSERT_OK(list.status());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ(list->at(0).name, "alley.1");  // by name
  EXPECT_EQ(list->at(1).name, "corridor-b");
}

TEST_F(ScenarioStoreTest, NamesAreCheckedUniqueAndNeverABuiltIn) {
  ASSERT_OK(store_->Create("taken", kMap).status());
  EXPECT_EQ(store_->Create("taken", kOtherMap).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->Get("taken")->map_json, kMap);  // the first one stays
  for (const std::string& bad : std::vector<std::string>{
           "", "has space", ".hidden", "a/b", "x'; DROP TABLE runs; --",
           std::string(kMaxScenarioNameChars + 1, 'n'), "representative", "room2", "map"}) {
    const engine::Status s = store_->Create(bad, kMap).status();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(s.field(), "name") << bad;
  }
  for (const char* bad_map : {"[1, 2]", "not json", "\"text\""}) {
    const engine::Status s = store_->Create("fine", bad_map).status();
    EXPECT_EQ(s.field(), "map") << bad_map;
  }
  EXPECT_EQ(store_->List()->size(), 1u);
}

TEST_F(ScenarioStoreTest, UpdateRenamesAndReplacesAndRefusesATakenName) {
  ASSERT_OK(store_->Create("one", kMap).status());
  ASSERT_OK(store_->Create("two", kMap).status());
  auto renamed = store_->Update("one", std::string("uno"), std::nullopt);
  ASSERT_OK(renamed.status());
  EXPECT_EQ(renamed->name, "uno");
  EXPECT_EQ(renamed->map_json, kMap);
  EXPECT_EQ(store_->Get("one").status().code(), StatusCode::kNotFound);
  auto replaced = store_->Update("uno", std::nullopt, std::string(kOtherMap));
  ASSERT_OK(replaced.status());
  EXPECT_EQ(store_->Get("uno")->map_json, kOtherMap);
  EXPECT_EQ(store_->Update("uno", std::string("two"), std::string(kMap)).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ(store_->Get("uno")->map_json, kOtherMap);  // nothing half-done
  EXPECT_EQ(store_->Update("ghost", std::string("x"), std::nullopt).status().code(),
            StatusCode::kNotFound);
  EXPECT_EQ(store_->Update("uno", std::string("room1"), std::nullopt).status().field(), "name");
}

TEST_F(ScenarioStoreTest, DeleteRemovesOnlyThatScenario) {
  ASSERT_OK(store_->Create("a", kMap).status());
  ASSERT_OK(store_->Create("b", kMap).status());
  ASSERT_OK(store_->Delete("a"));
  EXPECT_EQ(store_->Delete("a").code(), StatusCode::kNotFound);
  ASSERT_EQ(store_->List()->size(), 1u);
  EXPECT_EQ(store_->List()->front().name, "b");
}

}  // namespace
}  // namespace server
