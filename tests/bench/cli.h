#pragma once
// Running the servobench executable from a test: its exit code, stderr and stdout (kept in
// the test's scratch folder, named after the test), and a scratch folder of its own.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

namespace servobench_test {

struct Result {
  int exit_code;
  std::string err, out;
};

/// The executable the CLI tests run: this build's, or SERVOBENCH_TEST_EXECUTABLE's (the CLI
/// tests against another build: an older commit, to see which of them it fails).
inline std::string Executable() {
  const char* other = std::getenv("SERVOBENCH_TEST_EXECUTABLE");
  return other && *other ? other : SERVOBENCH_EXECUTABLE;
}

/// `env servobench args`: env is a shell prefix of VAR=value words.
inline Result Servobench(const std::string& args, const std::string& env = "") {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string stem = ::testing::TempDir() + "/cli_" + test->test_suite_name() + "_" + test->name();
  const std::string executable = Executable();
  const int status = std::system((env + " " + executable + " " + args + " 2>" + stem + ".err >" + stem +
                                  ".out").c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(stem + ".err"), slurp(stem + ".out")};
}

/// `bash -c command` (written to a script beside the test's output, so nothing needs quoting).
inline Result Shell(const std::string& command) {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string stem = ::testing::TempDir() + "/shell_" + test->test_suite_name() + "_" + test->name();
  std::ofstream(stem + ".sh") << command << "\n";
  const int status = std::system(("/bin/bash " + stem + ".sh 2>" + stem + ".err >" + stem + ".out").c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(stem + ".err"), slurp(stem + ".out")};
}

/// TempDir()/name, empty.
inline std::filesystem::path ScratchDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace servobench_test
