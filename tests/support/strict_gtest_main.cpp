// gtest main for the multi-process suites, where ctest runs one case per --gtest_filter: a run
// whose filter selects no test fails instead of passing silently.
#include <gtest/gtest.h>

#include <iostream>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  if (rc == 0 && !GTEST_FLAG_GET(list_tests) && ::testing::UnitTest::GetInstance()->test_to_run_count() == 0) {
    std::cerr << "no test matches the filter '" << GTEST_FLAG_GET(filter) << "'\n";
    return 1;
  }
  return rc;
}
