// Tags and notes on runs: validation naming the field, replacement semantics, the tag filter of
// ListRuns, tag counts, cascade on delete, and a database of schema 1 upgraded with its runs.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/run_store.h"
#include "tests/server/store/store_test_util.h"

namespace server {
namespace {

using engine::StatusCode;
using engine::StatusOr;
using testing_util::OpenMigrated;
using testing_util::TempDir;

class AnnotationsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = OpenMigrated(dir_.File("runs.db"));
    ASSERT_NE(db_, nullptr);
    store_ = std::make_unique<RunStore>(db_.get());
  }
  int64_t NewRun(const std::string& name) {
    StatusOr<std::pair<int64_t, int64_t>> ids = store_->CreateRun("eval", name, "{}", std::nullopt);
    EXPECT_TRUE(ids.ok()) << ids.status().ToString();
    return ids.ok() ? ids->first : 0;
  }
  std::vector<std::string> Tags(int64_t run) { return store_->GetRun(run).value().tags; }

  TempDir dir_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<RunStore> store_;
};

RunAnnotation TagsOnly(std::vector<std::string> tags) {
  RunAnnotation a;
  a.tags = std::move(tags);
  return a;
}

TEST_F(AnnotationsTest, ANewRunHasNoTagsAndAnEmptyNote) {
  const int64_t run = NewRun("fresh");
  EXPECT_TRUE(Tags(run).empty());
  EXPECT_EQ(store_->GetRun(run).value().note, "");
}

TEST_F(AnnotationsTest, TagsReplaceAsASortedSetAndTheNoteIsKeptWhenAbsent) {
  const int64_t run = NewRun("r");
  RunAnnotation both;
  both.tags = std::vector<std::string>{"seed-sweep", "lab", "lab", "v1.2"};
  both.note = "eta 0.001 looked flat;\nretry with 0.01";
  ASSERT_OK(store_->AnnotateRun(run, both));
  EXPECT_EQ(Tags(run), (std::vector<std::string>{"lab", "seed-sweep", "v1.2"}));
  EXPECT_EQ(store_->GetRun(run).value().note, *both.note);

  ASSERT_OK(store_->AnnotateRun(run, TagsOnly({"paper"})));  // the note stays
  EXPECT_EQ(Tags(run), (std::vector<std::string>{"paper"}));
  EXPECT_EQ(store_->GetRun(run).value().note, *both.note);

  RunAnnotation note_only;
  note_only.note = "";
  ASSERT_OK(store_->AnnotateRun(run, note_only));  // the tags stay
  EXPECT_EQ(Tags(run), (std::vector<std::string>{"paper"}));
  EXPECT_EQ(store_->GetRun(run).value().note, "");
  ASSERT_OK(store_->AnnotateRun(run, TagsOnly({})));
  EXPECT_TRUE(Tags(run).empty());
}

TEST_F(AnnotationsTest, BadAnnotationsAreRefusedNamingTheFieldAndChangeNothing) {
  const int64_t run = NewRun("r");
  ASSERT_OK(store_->AnnotateRun(run, TagsOnly({"kept"})));
  struct Case {
    RunAnnotation annotation;
    std::string field;
  };
  RunAnnotation long_note, control_note, tags_and_bad_note;
  long_note.note = std::string(kMaxNoteBytes + 1, 'x');
  control_note.note = std::string("bell\a");
  tags_and_bad_note.tags = std::vector<std::string>{"new"};
  tags_and_bad_note.note = std::string("nul\0here", 8);
  const std::vector<Case> cases = {
      {TagsOnly({"ok", ""}), "tags[1]"},
      {TagsOnly({"has space"}), "tags[0]"},
      {TagsOnly({"-leading"}), "tags[0]"},
      {TagsOnly({"new\nline"}), "tags[0]"},
      {TagsOnly({std::string(kMaxTagChars + 1, 'a')}), "tags[0]"},
      {TagsOnly(std::vector<std::string>(kMaxRunTags + 1, "t")), "tags"},
      {long_note, "note"},
      {control_note, "note"},
      {tags_and_bad_note, "note"},
  };
  for (const Case& c : cases) {
    const engine::Status s = store_->AnnotateRun(run, c.annotation);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.field;
    EXPECT_EQ(s.field(), c.field);
  }
  EXPECT_EQ(Tags(run), (std::vector<std::string>{"kept"}));  // nothing half-written
  EXPECT_EQ(store_->AnnotateRun(run + 100, TagsOnly({"x"})).code(), StatusCode::kNotFound);
}

TEST_F(AnnotationsTest, ListRunsFiltersByTagAndTagsCountTheirRuns) {
  const int64_t a = NewRun("a"), b = NewRun("b"), c = NewRun("c");
  ASSERT_OK(store_->AnnotateRun(a, TagsOnly({"lab", "seed1"})));
  ASSERT_OK(store_->AnnotateRun(b, TagsOnly({"lab"})));
  ASSERT_OK(store_->AnnotateRun(c, TagsOnly({"paper"})));
  RunQuery q;
  q.tag = "lab";
  auto listed = store_->ListRuns(q);
  ASSERT_OK(listed.status());
  ASSERT_EQ(listed->first.size(), 2u);
  EXPECT_EQ(listed->second, 2);
  EXPECT_EQ(listed->first[0].id, b);  // newest first
  EXPECT_EQ(listed->first[1].tags, (std::vector<std::string>{"lab", "seed1"}));
  q.tag = "la";  // exact, not a prefix
  EXPECT_EQ(store_->ListRuns(q)->second, 0);
  q.tag = "lab";
  q.name = "a";
  EXPECT_EQ(store_->ListRuns(q)->second, 1);

  auto tags = store_->ListTags();
  ASSERT_OK(tags.status());
  const std::vector<std::pair<std::string, int64_t>> want = {
      {"lab", 2}, {"paper", 1}, {"seed1", 1}};
  EXPECT_EQ(*tags, want);
  ASSERT_OK(store_->DeleteRun(a));  // its tags go with it
  EXPECT_EQ(store_->ListTags()->front(), (std::pair<std::string, int64_t>{"lab", 1}));
}

TEST_F(AnnotationsTest, AnnotatingBumpsTheVersionSoCachedListingsRefresh) {
  const int64_t run = NewRun("r");
  const uint64_t before = store_->version();
  ASSERT_OK(store_->AnnotateRun(run, TagsOnly({"x"})));
  EXPECT_GT(store_->version(), before);
}

TEST(AnnotationsUpgrade, ADatabaseOfSchemaOneKeepsItsRunsAndGainsEmptyAnnotations) {
  TempDir dir;
  StatusOr<std::vector<Migration>> shipped = LoadMigrations(testing_util::SourceMigrationsDir());
  ASSERT_OK(shipped.status());
  ASSERT_GE(shipped->size(), 2u);
  StatusOr<std::unique_ptr<Db>> db = Db::Open(dir.File("old.db"));
  ASSERT_OK(db.status());
  ASSERT_OK(Migrate(db->get(), {shipped->front()}).status());
  ASSERT_OK((*db)
                ->Run("INSERT INTO runs (kind, name, status, config_json, created_at) "
                      "VALUES ('train', 'old', 'succeeded', '{}', 'then')")
                .status());
  ASSERT_OK(Migrate(db->get(), *shipped).status());
  RunStore store(db->get());
  StatusOr<RunRecord> run = store.GetRun(1);
  ASSERT_OK(run.status());
  EXPECT_EQ(run->name, "old");
  EXPECT_EQ(run->note, "");
  EXPECT_TRUE(run->tags.empty());
  ASSERT_OK(store.AnnotateRun(1, TagsOnly({"legacy"})));
  EXPECT_EQ(store.GetRun(1)->tags, (std::vector<std::string>{"legacy"}));
}

}  // namespace
}  // namespace server
