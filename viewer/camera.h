// A Quake-style camera: map coordinates (x forward at yaw 0, y left, z up), yaw about +z, pitch up.
#pragma once

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace q3view {

struct Camera {
    glm::vec3 position{0.0f}; // eye, map units
    float yaw = 0.0f;         // degrees; 0 looks along +x, 90 along +y (the entity "angle" key)
    float pitch = 0.0f;       // degrees; positive looks up (note: the engine's pitch is positive down)
    float fovX = 90.0f;       // horizontal field of view, degrees (the engine's cg_fov)
    float nearPlane = 4.0f;   // map units
    float farPlane = 16384.0f;

    glm::vec3 forward() const; // unit view direction
    glm::vec3 right() const;   // unit, horizontal
    glm::vec3 up() const;      // unit, completes the frame
    glm::mat4 view() const;
    // Perspective for width/height aspect; the vertical fov follows from fovX.
    glm::mat4 projection(float aspect) const;
    float fovY(float aspect) const; // degrees

    // Window position of a world point for an image of width × height: x right, y down, pixel (i, j)
    // covering [i, i+1) × [j, j+1); z is the point's depth along forward (negative: behind the eye).
    glm::vec3 project(const glm::vec3& world, int width, int height) const;
    // The world-space unit direction through the window position (x, y) (same convention).
    glm::vec3 rayDirection(float x, float y, int width, int height) const;

    // Turns by mouse motion: yaw and pitch in degrees, pitch clamped to ±89.
    void turn(float yawDegrees, float pitchDegrees);
};

} // namespace q3view
