// The usvs program as a user meets it: exit codes and one-line messages for bad command lines,
// --version, usvs list, and the outcome line of a failed run.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <memory>
#include <string>

namespace {

struct ProgramRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

ProgramRun usvs(const std::string& arguments) {
  // Under the sanitizer build, LeakSanitizer would turn the program's exit code into its own
  // (23) for a leak in a third-party library at exit; the in-process tests check usvs for leaks.
  const std::string command =
      "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" " + std::string(USVS_BINARY_DIR) + "/usvs " +
      arguments + " 2>&1";
  ProgramRun r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

int line_count(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

TEST(UsvsProgram, EveryBadCommandLineExitsTwoWithOneLine) {
  for (const std::string args : {"run --seed abc", "run --no-such-option", "", "bench paper --trials 0",
                                 "bench paper --trials -5", "bench paper --jobs 0", "no-such-command"}) {
    const ProgramRun r = usvs(args);
    EXPECT_EQ(r.exit_code, 2) << "usvs " << args << "\n" << r.output;
    EXPECT_EQ(r.output.rfind("usvs: command line: ", 0), 0u) << "usvs " << args << "\n" << r.output;
    EXPECT_EQ(line_count(r.output), 1) << "usvs " << args << "\n" << r.output;
  }
  const ProgramRun trials = usvs("bench paper --trials -5");
  EXPECT_NE(trials.output.find("--trials"), std::string::npos) << trials.output;
}

TEST(UsvsProgram, BadSceneValuesExitTwoNamingTheCommandLine) {
  const ProgramRun r = usvs("run asymmetric --set servo.gian=0.5 --out /dev/null/x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output.rfind("usvs: command line: --set servo.gian = (unknown key)", 0), 0u) << r.output;
  EXPECT_NE(r.output.find("did you mean servo.gain?"), std::string::npos) << r.output;
}

TEST(UsvsProgram, VersionHelpAndList) {
  const ProgramRun version = usvs("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.output.rfind("usvs " USVS_VERSION_TEXT, 0), 0u) << version.output;
  const ProgramRun help = usvs("run --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("default: asymmetric-model-free"), std::string::npos) << help.output;
  const ProgramRun list = usvs("list");
  EXPECT_EQ(list.exit_code, 0) << list.output;
  for (const char* name : {"asymmetric-model-free", "soft-tissue", "domain", "paper", "kidney"})
    EXPECT_NE(list.output.find(name), std::string::npos) << name << "\n" << list.output;
}

TEST(UsvsProgram, AFailedRunSaysFailedAndExitsThree) {
  // Out of view at the target (a 1 cm field of view): the probe never left the target pose, yet
  // the episode failed, and says so.
  const std::string dir = ::testing::TempDir() + "/usvs_main_test_failed";
  const ProgramRun r = usvs("run asymmetric --set probe.width=0.01 --out " + dir);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("out_of_view after 0 iterations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("; failed;"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("recovered"), std::string::npos) << r.output;
}

}  // namespace
