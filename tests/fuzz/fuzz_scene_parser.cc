// libFuzzer harness for the scene boundary: the input bytes are parsed as scene JSON (comments
// allowed, as read_json_file does) and validated by bench::scene_from_json. No SceneModel is built
// (no mesh loading). usvs::InputError and nlohmann::json::exception are the only acceptable
// failures; anything else, a crash or a sanitizer report is a finding.
// Build: CC=clang CXX=clang++ cmake -S . -B build-fuzz -DUSVS_FUZZ=ON
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "bench/scene/scene.h"
#include "sim/core/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json root = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/true,
                                                      /*ignore_comments=*/true);
    const usvs::bench::SceneConfig config =
        usvs::bench::scene_from_json(root, "fuzz.json", "/work/main/scenes");
    (void)config.to_json().dump();
  } catch (const usvs::InputError&) {
  } catch (const nlohmann::json::exception&) {
  }
  return 0;
}
