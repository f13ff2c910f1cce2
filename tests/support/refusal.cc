#include "tests/support/refusal.h"

#include <gtest/gtest.h>

#include "tests/support/run_trowel.h"

namespace trowel::testing {

void ExpectRefused(const TempDir& dir, const std::vector<std::string>& args,
                   const std::string& message, double bound_s) {
  const auto before = dir.Entries();
  const auto run = RunTrowelWithin(bound_s, args);
  std::string command = "trowel";
  for (const std::string& a : args) command += " " + a.substr(0, 80);
  ASSERT_FALSE(run.timed_out) << command << ": still running after " << bound_s << " s";
  EXPECT_EQ(run.exit_code, 1) << command << "\n" << run.err;
  EXPECT_EQ(LineCount(run.err), 1) << command << "\n" << run.err;
  EXPECT_NE(run.err.find(message), std::string::npos)
      << command << "\nexpected \"" << message << "\" in: " << run.err;
  EXPECT_EQ(dir.Entries(), before) << command << ": wrote a file";
}

}  // namespace trowel::testing
