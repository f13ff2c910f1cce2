#include "dynamics/csv.h"

#include <gtest/gtest.h>

namespace trowel::dynamics {
namespace {

TEST(Csv, ReadsHeaderRowsAndNumbers) {
  std::string error;
  const auto t = ParseCsv("a,b\n1, 2.5\n\n-3,4e-2\n", "x.csv", &error);
  ASSERT_TRUE(t) << error;
  EXPECT_EQ(t->Column("b"), 1);
  EXPECT_EQ(t->Column("c"), -1);
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_EQ(t->rows[1].line, 4);
  double v = 0;
  ASSERT_TRUE(CsvNumber(*t, t->rows[1], 1, &v, &error));
  EXPECT_DOUBLE_EQ(v, 0.04);
}

TEST(Csv, ErrorsNameSourceAndLine) {
  std::string error;
  EXPECT_FALSE(ParseCsv("", "empty.csv", &error));
  EXPECT_EQ(error, "empty.csv: empty file (no header row)");
  EXPECT_FALSE(ParseCsv("a,b\n1,2\n3\n", "short.csv", &error));
  EXPECT_EQ(error, "short.csv line 3: 1 fields, but the header has 2");
  EXPECT_FALSE(ParseCsv("a,a\n", "twice.csv", &error));
  EXPECT_EQ(error, "twice.csv line 1: column a appears twice in the header");
  const auto t = ParseCsv("a,b\n1,abc\n1,nan\n1,\n", "n.csv", &error);
  ASSERT_TRUE(t);
  double v = 0;
  EXPECT_FALSE(CsvNumber(*t, t->rows[0], 1, &v, &error));
  EXPECT_EQ(error, "n.csv line 2, column b: 'abc' is not a number");
  EXPECT_FALSE(CsvNumber(*t, t->rows[1], 1, &v, &error));
  EXPECT_EQ(error, "n.csv line 3, column b: 'nan' is not a finite number");
  EXPECT_FALSE(CsvNumber(*t, t->rows[2], 1, &v, &error));
  EXPECT_EQ(error, "n.csv line 4, column b: empty field");
  EXPECT_EQ(RequireCsvColumn(*t, "z", &error), -1);
  EXPECT_EQ(error, "n.csv: missing column z");
}

}  // namespace
}  // namespace trowel::dynamics
