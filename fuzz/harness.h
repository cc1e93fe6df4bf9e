// The fuzzed entry points, shared by the libFuzzer targets (fuzz/fuzz_*.cpp) and by the regression test
// that replays every input the fuzzers ever found (tests/reliability/test_fuzz_regressions.cpp).
//
// Each function feeds the bytes to one parser and then exercises what the light compiler does with the
// result. It returns normally when the input is accepted or rejected with bsp::FormatError (the one
// documented way to reject input). Anything else is a finding: a crash or sanitizer report, an exception
// of another type (libFuzzer reports it as a crash), or a broken invariant (checked with q3fuzz::check,
// which aborts).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace q3fuzz {

// Aborts with a message when `condition` is false: an invariant of the parsed result is broken.
void check(bool condition, const char* what);

// bsp::parseBsp; on success serializeBsp → parseBsp must give the same lumps again.
void runBsp(std::span<const uint8_t> bytes);
// bsp::parseEntities and every typed getter; serializeEntities → parseEntities must round-trip.
void runEntities(std::span<const uint8_t> bytes);
// bsp::parseMap; patches hold width × height points, lights()/worldspawn() are consistent.
void runMap(std::span<const uint8_t> bytes);
// bsp::parseSrf and SrfFile::resolved.
void runSrf(std::span<const uint8_t> bytes);
// bsp::ShaderLibrary::addScript and every query on the shaders it defines.
void runShader(std::span<const uint8_t> bytes);
// bsp::FileSystem over `scratch`/baseq3 holding the bytes as a .pk3: list, describe and read what it
// lists. `scratch` is an existing folder the function may overwrite.
void runPk3(std::span<const uint8_t> bytes, const std::filesystem::path& scratch);
// bsp::decodeImage. The first byte picks the file name's extension (.tga, .jpg, .png, none), the rest
// is the file.
void runImage(std::span<const uint8_t> bytes);

// The targets by name, as the fuzz/ folder and the regression folders name them.
struct Target {
    const char* name;
    void (*run)(std::span<const uint8_t>, const std::filesystem::path& scratch);
};
const std::vector<Target>& targets();

} // namespace q3fuzz
