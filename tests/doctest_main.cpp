// The test executables' main: doctest's, plus one guard. ctest runs each test case by
// name (doctest_discover_tests passes --test-case=NAME); a name the filter cannot match
// (CMake splits a name at ';', so the registered name is cut short) would run nothing and
// pass. A filtered run in which no test case passed the filters fails instead.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>
#include <string_view>

namespace {

struct RunCounts {
  bool ran = false;       // a test run (not a query such as --list-test-cases) ended
  unsigned selected = 0;  // test cases that passed the filters
};
RunCounts g_counts;

struct CountSelected : doctest::IReporter {
  explicit CountSelected(const doctest::ContextOptions&) {}
  void report_query(const doctest::QueryData&) override {}
  void test_run_start() override {}
  void test_run_end(const doctest::TestRunStats& s) override {
    g_counts.ran = true;
    g_counts.selected = s.numTestCasesPassingFilters;
  }
  void test_case_start(const doctest::TestCaseData&) override {}
  void test_case_reenter(const doctest::TestCaseData&) override {}
  void test_case_end(const doctest::CurrentTestCaseStats&) override {}
  void test_case_exception(const doctest::TestCaseException&) override {}
  void subcase_start(const doctest::SubcaseSignature&) override {}
  void subcase_end() override {}
  void log_assert(const doctest::AssertData&) override {}
  void log_message(const doctest::MessageData&) override {}
  void test_case_skipped(const doctest::TestCaseData&) override {}
};
REGISTER_LISTENER("count_selected", 1, CountSelected);

}  // namespace

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int rc = context.run();
  bool by_name = false;
  for (int k = 1; k < argc; ++k) {
    const std::string_view a = argv[k];
    by_name = by_name || a.starts_with("--test-case=") || a.starts_with("-tc=");
  }
  if (rc == 0 && by_name && g_counts.ran && g_counts.selected == 0) {
    std::fprintf(stderr,
                 "%s: no test case matches the --test-case filter (a ';' in a TEST_CASE name "
                 "cuts it short in ctest's registry): nothing was tested\n",
                 argv[0]);
    return 1;
  }
  return rc;
}
