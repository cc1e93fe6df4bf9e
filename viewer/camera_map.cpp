#include "camera_map.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace q3view {

namespace {

std::string lowerCase(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return text;
}

// Entities the game draws as models of its own (pickups, flags), and the old intermission points.
bool removedForTheView(const bsp::Entity& entity) {
    const std::string name = lowerCase(entity.classname());
    for (const char* prefix : {"item_", "weapon_", "ammo_", "holdable_"})
        if (name.starts_with(prefix)) return true;
    return name == "team_ctf_redflag" || name == "team_ctf_blueflag" || name == "team_ctf_neutralflag" ||
           name == "info_player_intermission";
}

std::string numbers(std::initializer_list<float> values) {
    std::string text;
    char buffer[32];
    for (float value : values) {
        std::snprintf(buffer, sizeof buffer, "%.3f", double(value));
        text += (text.empty() ? "" : " ") + std::string(buffer);
    }
    return text;
}

} // namespace

std::vector<bsp::Entity> withIntermissionView(const std::vector<bsp::Entity>& entities,
                                              const GameView& view) {
    std::vector<bsp::Entity> kept;
    std::copy_if(entities.begin(), entities.end(), std::back_inserter(kept),
                 [](const bsp::Entity& entity) { return !removedForTheView(entity); });
    bsp::Entity camera;
    camera.set("classname", "info_player_intermission");
    camera.set("origin", numbers({view.x, view.y, view.z}));
    camera.set("angles", numbers({view.pitch, view.yaw, 0.0f}));
    kept.push_back(camera);
    return kept;
}

} // namespace q3view
