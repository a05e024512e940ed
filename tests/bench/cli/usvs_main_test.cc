// The usvs program as a user meets it: exit codes and one-line messages for bad command lines,
// --version, usvs list, and the outcome line of a failed run.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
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
                                 "bench paper --trials -5", "bench paper --jobs 0", "no-such-command",
                                 "slice --mesh m.stl --pose '0 0 0 0 0 0' --bmode b.png --bmode-array phased"}) {
    const ProgramRun r = usvs(args);
    EXPECT_EQ(r.exit_code, 2) << "usvs " << args << "\n" << r.output;
    EXPECT_EQ(r.output.rfind("usvs: command line: ", 0), 0u) << "usvs " << args << "\n" << r.output;
    EXPECT_EQ(line_count(r.output), 1) << "usvs " << args << "\n" << r.output;
  }
  const ProgramRun trials = usvs("bench paper --trials -5");
  EXPECT_NE(trials.output.find("--trials"), std::string::npos) << trials.output;
}

TEST(UsvsProgram, SliceWritesLinearAndConvexBmodeImages) {
  const std::string dir = ::testing::TempDir() + "/usvs_main_test_bmode";
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  const std::string slice = "slice --mesh " + std::string(USVS_SOURCE_DIR) + "/meshes/kidney.stl --pose '0 -0.05 0 0 0 0' --bmode ";
  ASSERT_EQ(usvs(slice + dir + "/linear.png").exit_code, 0);
  ASSERT_EQ(usvs(slice + dir + "/convex.png --bmode-array convex").exit_code, 0);
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string linear = bytes(dir + "/linear.png"), convex = bytes(dir + "/convex.png");
  EXPECT_GT(linear.size(), 1000u);
  EXPECT_GT(convex.size(), 1000u);
  EXPECT_NE(linear, convex);
  // --bmode-array alone has no image to act on.
  const ProgramRun alone = usvs("slice --mesh m.stl --pose '0 0 0 0 0 0' --bmode-array convex");
  EXPECT_EQ(alone.exit_code, 2) << alone.output;
  // Compounding: another image of the same scatterers; an even count, or a convex array, is refused.
  ASSERT_EQ(usvs(slice + dir + "/compound.png --bmode-compound 5").exit_code, 0);
  const std::string compound = bytes(dir + "/compound.png");
  EXPECT_GT(compound.size(), 1000u);
  EXPECT_NE(compound, linear);
  const ProgramRun even = usvs(slice + dir + "/even.png --bmode-compound 4");
  EXPECT_EQ(even.exit_code, 2) << even.output;
  EXPECT_NE(even.output.find("--bmode-compound: expected an odd integer in [1, 15], got 4"), std::string::npos) << even.output;
  const ProgramRun fan = usvs(slice + dir + "/fan.png --bmode-array convex --bmode-compound 3");
  EXPECT_EQ(fan.exit_code, 2) << fan.output;
  EXPECT_EQ(fan.output, "usvs: command line: --bmode-compound 3: expected 1 with --bmode-array convex (compounding steers a linear array)\n");
}

TEST(UsvsProgram, BadSceneValuesExitTwoNamingTheCommandLine) {
  const ProgramRun r = usvs("run asymmetric --set servo.gian=0.5 --out /dev/null/x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output.rfind("usvs: command line: --set servo.gian = (unknown key)", 0), 0u) << r.output;
  EXPECT_NE(r.output.find("did you mean servo.gain?"), std::string::npos) << r.output;
}

TEST(UsvsProgram, ANumberBeyondADoubleIsAnInputError) {
  const ProgramRun r = usvs("run asymmetric --set servo.gain=1e400");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output, "usvs: command line: --set servo.gain = 1e400: expected a number within +-1.8e308\n");
}

TEST(UsvsProgram, TargetSearchWithoutAUsablePlaneSaysWhatToTry) {
  // A 30 cm organ does not fit the 8 x 12 cm field of view: no candidate is usable.
  const ProgramRun r = usvs("target-search asymmetric --candidates 2 --set object.mesh=null "
                            "--set \"object.organ={\\\"seed\\\":0,\\\"size_mm\\\":300}\"");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("usvs: no usable plane among 2 candidates"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"target_pose\": \"auto\""), std::string::npos) << r.output;
}

TEST(UsvsProgram, TargetSearchSaysWhenItHasNoNoiseModelToRankBy) {
  // Every plane scores a pose noise of 0 (a B-mode scene's snake is not what it ranks by).
  const ProgramRun r = usvs("target-search soft-tissue-bmode --candidates 30 --verify 0");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("soft-tissue-bmode.json has no contour noise model: every plane's pose noise is 0"),
            std::string::npos) << r.output;
  const ProgramRun noisy =
      usvs("target-search soft-tissue-bmode --candidates 30 --verify 0 --set sensing.noise_sigma=0.0003");
  EXPECT_EQ(noisy.exit_code, 0) << noisy.output;
  EXPECT_EQ(noisy.output.find("no contour noise model"), std::string::npos) << noisy.output;
}

TEST(UsvsProgram, TargetSearchPrintsItsRankingAsJsonWithMeasuredRecovery) {
  const ProgramRun r = usvs("target-search asymmetric --set arm.mode=kinematic --candidates 300 --images 3 "
                            "--verify 2 --verify-top 2 --top 3 --json 2>/dev/null");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const size_t open = r.output.find('{');
  ASSERT_NE(open, std::string::npos) << r.output;
  // One JSON object: candidates with a six-number pose, a score and the measured recovery.
  EXPECT_NE(r.output.find("\"candidates\": ["), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"recovery\": "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"refused\": {"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"current\": {"), std::string::npos) << r.output;  // the scene's own target, scored too
}

TEST(UsvsProgram, UnsetRemovesABlockAndNamesAnUnknownKey) {
  // anatomy draws its targets by a rule; with it removed a fixed target_pose runs alone.
  const ProgramRun fixed = usvs("run anatomy --unset target --set \"target_pose=[0.005,-0.003,0.045,-0.9,1.2,-1.4]\" "
                                "--set stop.max_iterations=3 --set arm.mode=kinematic --out out/tests/unset");
  EXPECT_NE(fixed.exit_code, 2) << fixed.output;
  EXPECT_EQ(fixed.output.find("warning"), std::string::npos) << fixed.output;
  const ProgramRun bad = usvs("run anatomy --unset servo.gian");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(line_count(bad.output), 1) << bad.output;
  EXPECT_NE(bad.output.find("--unset = servo.gian"), std::string::npos) << bad.output;
}

TEST(UsvsProgram, ABmodeSourceSaysItDropsTheScenesNoiseModel) {
  const ProgramRun r = usvs("run soft-tissue --set sensing.source=bmode --set stop.max_iterations=1 --out " +
                            (std::filesystem::temp_directory_path() / "usvs_bmode_noise_warning").string());
  EXPECT_NE(r.output.find("the scene's contour noise model (sensing.noise_sigma, jitter_sigma, dropout) has no effect"),
            std::string::npos) << r.output;
}

TEST(UsvsProgram, MeshOrganWritesAShapeFamilyAndRefusesTooFewFaces) {
  const std::string dir = ::testing::TempDir() + "/usvs_mesh_family";
  const ProgramRun bone = usvs("mesh organ --family bone --seed 4 --faces 3000 --size-mm 200 --out " + dir);
  ASSERT_EQ(bone.exit_code, 0) << bone.output;
  EXPECT_NE(bone.output.find("bone-4.stl"), std::string::npos) << bone.output;
  // The file is a closed mesh of the longest side asked for: it slices through its middle.
  const ProgramRun slice = usvs("slice --mesh " + dir + "/bone-4.stl --pose \"0 0 0 0 1.5707963 0\"");
  EXPECT_EQ(slice.exit_code, 0) << slice.output;
  const ProgramRun few = usvs("mesh organ --family vessel --faces 100 --out " + dir);
  EXPECT_EQ(few.exit_code, 2) << few.output;
  EXPECT_EQ(line_count(few.output), 1) << few.output;
  EXPECT_NE(few.output.find("--faces"), std::string::npos) << few.output;
  EXPECT_NE(usvs("mesh organ --family kidney --out " + dir).exit_code, 0);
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

TEST(UsvsProgram, WarnsAboutSettingsThatCannotActAndMeshesInMillimetres) {
  const std::string dir = ::testing::TempDir() + "/usvs_main_test_warnings";
  // The default scene moves away at a velocity: a start offset does nothing there.
  const ProgramRun offset = usvs("run --set stop.max_iterations=3 --set \"start.offset=[0.003,0,0,0,0,0.05]\" --out " + dir);
  EXPECT_NE(offset.output.find("usvs: warning: --set start.offset has no effect here: start.mode is \"velocity\""),
            std::string::npos)
      << offset.output;
  const ProgramRun bias = usvs("run asymmetric --set stop.max_iterations=3 --set \"odometry.translation_bias=[0.001,0,0]\" --out " + dir);
  EXPECT_NE(bias.output.find("--set odometry.translation_bias has no effect here"), std::string::npos) << bias.output;
  // The kidney is in metres: read at 1000x it is 1000 times too large, at 0.001 1000 times too
  // small; the suggestion undoes the scale given.
  const ProgramRun big = usvs("run asymmetric --mesh-scale 1000 --out " + dir);
  EXPECT_NE(big.output.find("a mesh in millimetres? try --mesh-scale 1\n"), std::string::npos) << big.output;
  EXPECT_EQ(big.exit_code, 3);
  const ProgramRun small = usvs("run asymmetric --mesh-scale 0.001 --out " + dir);
  EXPECT_NE(small.output.find("a mesh in metres read as millimetres? try --mesh-scale 1\n"), std::string::npos)
      << small.output;
  // A start offset in millimetres and degrees is named as such, not as an unreachable pose.
  const ProgramRun mm = usvs("run asymmetric --set \"start.offset=[2,-2,2.5,5,-6,4]\"");
  EXPECT_EQ(mm.exit_code, 2) << mm.output;
  EXPECT_NE(mm.output.find("numbers like these are millimetres and degrees"), std::string::npos) << mm.output;
  // A missing --mesh is the option's fault; a misspelt section is named before what it leaves out.
  const ProgramRun missing = usvs("run --mesh /nosuch.stl");
  EXPECT_NE(missing.output.find("usvs: command line: --mesh = /nosuch.stl: expected an existing mesh file"),
            std::string::npos) << missing.output;
  const std::string typo = dir + "/typo.json";
  std::ofstream(typo) << "{ \"objekt\": { \"mesh\": \"kidney.stl\" }, \"target_pose\": [0, 0, 0.05, 0, 0, 0] }";
  const ProgramRun section = usvs("run " + typo);
  EXPECT_NE(section.output.find("objekt = (unknown key)"), std::string::npos) << section.output;
  EXPECT_NE(section.output.find("(did you mean object?)"), std::string::npos) << section.output;
}

TEST(UsvsProgram, RunReplacesItsPreviousFilesAndSaysSo) {
  const std::string dir = ::testing::TempDir() + "/usvs_main_test_replace";
  std::system(("mkdir -p " + dir + " && echo stale > " + dir + "/episode.png").c_str());
  const ProgramRun r = usvs("run asymmetric --set stop.max_iterations=3 --out " + dir);
  EXPECT_NE(r.output.find("usvs: replacing the previous run in " + dir), std::string::npos) << r.output;
  EXPECT_NE(std::system(("test -e " + dir + "/episode.png").c_str()), 0);  // the stale plot is gone
  EXPECT_EQ(std::system(("test -e " + dir + "/trace.csv").c_str()), 0);
}

TEST(UsvsProgram, ReplayReRunsOneTrialOfABenchRun) {
  const std::string dir = ::testing::TempDir() + "/usvs_main_test_bench";
  std::system(("rm -rf " + dir).c_str());
  const ProgramRun bench = usvs("bench paper --trials 1 --jobs 2 --out " + dir);
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  const ProgramRun replay = usvs("replay " + dir + " --job 2");
  EXPECT_EQ(replay.exit_code, 0) << replay.output;  // job 2: the asymmetric scene, which converges
  EXPECT_NE(replay.output.find("the replay matches the row in results.csv"), std::string::npos) << replay.output;
  EXPECT_EQ(std::system(("test -s " + dir + "/replay-job-2/trace.csv").c_str()), 0);
  const ProgramRun outside = usvs("replay " + dir + " --job 6");
  EXPECT_EQ(outside.exit_code, 2) << outside.output;
  EXPECT_NE(outside.output.find("--job = 6: expected a job of suite paper in [0, 6)"), std::string::npos) << outside.output;
}

}  // namespace
