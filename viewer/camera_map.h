// For measuring q3view against the game: a copy of a map whose intermission camera is a given view, so the
// game's `levelshot` (which goes straight to the intermission) shows exactly that view, with the pickups and
// flags removed (q3view does not draw game entities).
#pragma once

#include <string>
#include <vector>

#include "bsp/entities.h"

namespace q3view {

struct GameView {
    float x = 0, y = 0, z = 0; // the eye, map units
    float yaw = 0, pitch = 0;  // degrees, as the game signs them (pitch positive looks down)
};

// The entities with every item_, weapon_, ammo_, holdable_ and CTF flag entity and every
// info_player_intermission removed, and one info_player_intermission at the view ("angles" "PITCH YAW 0").
std::vector<bsp::Entity> withIntermissionView(const std::vector<bsp::Entity>& entities, const GameView& view);

} // namespace q3view
