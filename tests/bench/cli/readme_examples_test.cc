// The README's example session, run line by line from the project root, each line checked for
// what the README says it shows: its exit code, words of its output, the files it writes. A line
// of the block without a check here fails, so the block and its checks move together. `usvs` is
// the built program; scripts run with Debian's /usr/bin/python3.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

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

// What a line must show.
struct Check {
  std::string starts_with;              // the README line begins so
  int exit_code;                        // -1: 0 or 3 (an episode's outcome is the result)
  std::vector<std::string> output;      // words the output holds
  std::vector<std::string> no_output;   // words it must not hold
  std::vector<std::string> files;       // written, non-empty (relative to the project root)
};

const std::vector<Check>& checks() {
  static const std::vector<Check> table = {
      {"usvs list", 0, {"asymmetric", "soft-tissue-bmode", "paper", "kidney"}, {}, {}},
      {"usvs run asymmetric --out", 0, {"converged", "pose recovered"}, {"warning"},
       {"out/examples/asymmetric/trace.csv", "out/examples/asymmetric/summary.json"}},
      {"usvs run asymmetric --set servo.gain=0.5", 0, {"converged", "pose recovered"}, {"warning"},
       {"out/examples/gain/summary.json"}},
      {"usvs slice", 0, {"\"area\"", "\"interaction_matrix\"", "\"features\""}, {"warning", "outside"},
       {"out/examples/slice.png"}},
      {"usvs render", 0, {"wrote out/examples/asymmetric.png"}, {}, {"out/examples/asymmetric.png"}},
      {"usvs bench paper", 0, {"success [Wilson 95%]", "recov", "soft-tissue", "60 of 60 jobs done"}, {},
       {"out/examples/paper/results.csv", "out/examples/paper/summary.json"}},
      {"usvs replay", -1, {"the replay matches the row in results.csv"}, {"differs"}, {"out/examples/replay.mp4"}},
      {"scripts/plot_trace.py", 0, {}, {"Traceback"}, {"out/examples/asymmetric/episode.png"}},
      {"scripts/plot_bench.py", 0, {}, {"Traceback"}, {}},
      // The anatomy scene's features are the eccentricity vector's (servo.orientation): the trace
      // and the plot name them ecc_cos and ecc_sin. Later rows win over the shorter prefixes above.
      {"usvs run anatomy", -1, {"anatomy:"}, {"warning"}, {"out/examples/bone/trace.csv"}},
      {"scripts/plot_trace.py out/examples/bone", 0, {}, {"Traceback"}, {"out/examples/bone/episode.png"}},
  };
  return table;
}

bool contains(const std::string& text, const std::string& word) { return text.find(word) != std::string::npos; }

TEST(ReadmeExamples, EveryLineRunsAndShowsWhatTheReadmeSays) {
  const std::vector<std::string> commands = readme_examples();
  ASSERT_GE(commands.size(), 5u) << "the README's example block is missing or empty";
  const fs::path root(USVS_SOURCE_DIR);
  for (const std::string& example : commands) {
    const Check* check = nullptr;
    for (const Check& c : checks())
      if (example.rfind(c.starts_with, 0) == 0) check = &c;
    ASSERT_NE(check, nullptr) << "no check for the README line: " << example;
    for (const std::string& file : check->files) fs::remove(root / file);
    std::string command = example;
    if (command.rfind("usvs ", 0) == 0) command = std::string(USVS_BINARY_DIR) + "/usvs " + command.substr(5);
    else if (command.rfind("scripts/", 0) == 0 && command.find(".py") != std::string::npos) command = "/usr/bin/python3 " + command;
    // Under the sanitizer build the program's own leak check is left to the in-process tests.
    command = "cd '" + root.string() + "' && ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" " +
              command + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string output;
    std::array<char, 4096> buffer;
    while (fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
    const int status = pclose(pipe);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (check->exit_code < 0) EXPECT_TRUE(code == 0 || code == 3) << example << "\nexit " << code << "\n" << output;
    else EXPECT_EQ(code, check->exit_code) << example << "\n" << output;
    for (const std::string& word : check->output) EXPECT_TRUE(contains(output, word)) << example << ": no '" << word << "' in\n" << output;
    for (const std::string& word : check->no_output) EXPECT_FALSE(contains(output, word)) << example << ": '" << word << "' in\n" << output;
    for (const std::string& file : check->files) {
      EXPECT_TRUE(fs::is_regular_file(root / file)) << example << ": " << file << " not written";
      if (fs::is_regular_file(root / file)) EXPECT_GT(fs::file_size(root / file), 0u) << file;
    }
  }
  // The first episode's summary says what its line says: the pose recovered.
  std::ifstream in(root / "out/examples/asymmetric/summary.json");
  std::stringstream summary;
  summary << in.rdbuf();
  EXPECT_TRUE(contains(summary.str(), "\"outcome\": \"recovered\"")) << summary.str().substr(0, 400);
}

}  // namespace
