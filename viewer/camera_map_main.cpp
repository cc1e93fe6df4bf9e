// q3view-camera-map IN.bsp OUT.bsp X Y Z YAW PITCH: writes a copy of IN whose intermission camera is that
// view (the game's pitch sign: positive looks down), for scripts/engine-compare.sh. IN is left untouched.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bsp/bsp.h"
#include "bsp/entities.h"
#include "bsp/error.h"
#include "camera_map.h"

int main(int argc, char** argv) {
    if (argc != 8) {
        std::fputs("usage: q3view-camera-map IN.bsp OUT.bsp X Y Z YAW PITCH\n", stderr);
        return 2;
    }
    try {
        q3view::GameView view;
        float* fields[] = {&view.x, &view.y, &view.z, &view.yaw, &view.pitch};
        for (int i = 0; i < 5; ++i) {
            char* end = nullptr;
            *fields[i] = std::strtof(argv[3 + i], &end);
            if (end == argv[3 + i] || *end != '\0') {
                std::fprintf(stderr, "q3view-camera-map: '%s' is not a number\n", argv[3 + i]);
                return 2;
            }
        }
        bsp::Bsp map = bsp::readBsp(argv[1]);
        const std::vector<bsp::Entity> entities = bsp::parseEntities(map.entities, argv[1]);
        map.entities = bsp::serializeEntities(q3view::withIntermissionView(entities, view)) + '\0';
        bsp::writeBspAtomic(map, argv[2]);
    } catch (const std::exception& error) {
        std::fprintf(stderr, "q3view-camera-map: %s\n", error.what());
        return 1;
    }
    return 0;
}
