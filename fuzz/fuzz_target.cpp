// One libFuzzer target: Q3FUZZ_TARGET names the entry point of fuzz/harness.h (bsp, entities, map, srf,
// shader, pk3, image). fuzz/CMakeLists.txt builds this file once per target.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <unistd.h>

#include "fuzz/harness.h"

#ifndef Q3FUZZ_TARGET
#error "define Q3FUZZ_TARGET to the harness name"
#endif

namespace {

// A private scratch folder for the pk3 target, made once per fuzzing process and removed at exit.
struct Scratch {
    std::filesystem::path path;
    Scratch() {
        const char* shm = "/dev/shm";
        std::string pattern = std::string(std::filesystem::is_directory(shm) ? shm : "/tmp") + "/q3fuzz-XXXXXX";
        if (!::mkdtemp(pattern.data())) std::abort();
        path = pattern;
    }
    ~Scratch() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

const q3fuzz::Target& target() {
    static const q3fuzz::Target* const found = [] {
        for (const q3fuzz::Target& t : q3fuzz::targets())
            if (std::string_view(t.name) == Q3FUZZ_TARGET) return &t;
        std::abort();
    }();
    return *found;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const Scratch scratch;
    target().run(std::span<const uint8_t>(data, size), scratch.path);
    return 0;
}
