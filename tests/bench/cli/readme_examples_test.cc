// The README's example session, run line by line from the project root: every command of the
// block between "<!-- examples" and "<!-- /examples -->" must exit 0 (or 3 for an episode that
// ends without converging, which is a result). `usvs` is the built program, scripts run with
// Debian's /usr/bin/python3.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> readme_examples() {
  std::ifstream in(std::string(USVS_SOURCE_DIR) + "/README.md");
  std::vector<std::string> commands;
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("<!-- examples", 0) == 0) inside = true;
    else if (line.rfind("<!-- /examples", 0) == 0) inside = false;
    else if (inside && line.rfind("    ", 0) == 0) commands.push_back(line.substr(4));
  }
  return commands;
}

TEST(ReadmeExamples, EveryLineRuns) {
  const std::vector<std::string> commands = readme_examples();
  ASSERT_GE(commands.size(), 5u) << "the README's example block is missing or empty";
  for (const std::string& example : commands) {
    std::string command = example;
    if (command.rfind("usvs ", 0) == 0) command = std::string(USVS_BINARY_DIR) + "/usvs " + command.substr(5);
    else if (command.rfind("scripts/", 0) == 0 && command.find(".py") != std::string::npos) command = "/usr/bin/python3 " + command;
    // Under the sanitizer build the program's own leak check is left to the in-process tests.
    command = "cd '" + std::string(USVS_SOURCE_DIR) + "' && ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" " +
              command + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string output;
    std::array<char, 4096> buffer;
    while (fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
    const int status = pclose(pipe);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    EXPECT_TRUE(code == 0 || code == 3) << example << "\nexit " << code << "\n" << output;
  }
}

}  // namespace
