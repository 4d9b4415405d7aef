// The command line is built from its subcommands' registry (bench/commands/), after the
// plug-ins it names are loaded: a test-only subcommand from one file reaches --help and
// runs with its exit code; a plug-in's law is in run's --help, its flags' laws and describe.

#include <filesystem>

#include <gtest/gtest.h>

#include "tests/bench/cli.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using servobench_test::Result;
using servobench_test::Shell;

std::string Plugin(const std::string& kind) {
  return fs::canonical(fs::path(SERVOBENCH_TEST_PLUGIN_DIR) / ("libtest_plugin_" + kind + ".so")).string();
}

TEST(SubcommandTest, ATestOnlySubcommandFromOneFileIsOnTheCommandLine) {
  const std::string exe = SERVOBENCH_TEST_COMMANDS_EXECUTABLE;
  const Result help = Shell(exe + " --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("test-greet"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("sweep"), std::string::npos) << help.out;   // beside the built-in ones
  const Result greeted = Shell(exe + " test-greet world --times 3 --exit-with-count");
  EXPECT_EQ(greeted.exit_code, 3);
  EXPECT_EQ(greeted.out, "hello world\nhello world\nhello world\n");
  const Result bad = Shell(exe + " test-greet world --times 11");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, "servobench: test-greet: --times must be in [1, 10]\n");
  const Result missing = Shell(exe + " test-greet");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("name is required"), std::string::npos) << missing.err;
  // the servobench executable has no test-only subcommand
  EXPECT_EQ(Shell(servobench_test::Executable() + " --help").out.find("test-greet"), std::string::npos);
}

TEST(SubcommandTest, APluginsLawIsInHelpAndDescribe) {
  const std::string exe = servobench_test::Executable(), plugin = Plugin("good");
  const Result help = Shell(exe + " run --plugin " + plugin + " --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("test_plugin_blob2d:"), std::string::npos) << help.out;   // the laws listed below
  // blob2d's own flag, now also the plug-in law's
  EXPECT_NE(help.out.find("test_plugin_blob2d]"), std::string::npos) << help.out;
  for (const std::string form : {" --plugin " + plugin, " --plugin=" + plugin}) {
    const Result described = Shell(exe + " describe test_plugin_blob2d" + form);
    EXPECT_EQ(described.exit_code, 0) << described.err;
    EXPECT_NE(described.out.find("angle_unit"), std::string::npos) << described.out;
  }
  const Result bad = Shell(exe + " describe --plugin /nonexistent/plugin.so");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, "servobench: plugin '/nonexistent/plugin.so': no such file\n");
}

}  // namespace
}  // namespace servobench
