#include "camera.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/trigonometric.hpp>

namespace q3view {

namespace {
constexpr glm::vec3 kWorldUp{0.0f, 0.0f, 1.0f};
}

glm::vec3 Camera::forward() const {
    const float yawRadians = glm::radians(yaw);
    const float pitchRadians = glm::radians(pitch);
    return {std::cos(pitchRadians) * std::cos(yawRadians), std::cos(pitchRadians) * std::sin(yawRadians),
            std::sin(pitchRadians)};
}

glm::vec3 Camera::right() const {
    const float yawRadians = glm::radians(yaw);
    return {std::sin(yawRadians), -std::cos(yawRadians), 0.0f};
}

glm::vec3 Camera::up() const {
    return glm::cross(right(), forward());
}

glm::mat4 Camera::view() const {
    return glm::lookAt(position, position + forward(), up());
}

float Camera::fovY(float aspect) const {
    return glm::degrees(2.0f * std::atan(std::tan(glm::radians(fovX) * 0.5f) / aspect));
}

glm::mat4 Camera::projection(float aspect) const {
    return glm::perspective(glm::radians(fovY(aspect)), aspect, nearPlane, farPlane);
}

glm::vec3 Camera::project(const glm::vec3& world, int width, int height) const {
    const float aspect = float(width) / float(height);
    const glm::vec4 clip = projection(aspect) * view() * glm::vec4(world, 1.0f);
    const float depth = glm::dot(world - position, forward());
    const glm::vec3 ndc = glm::vec3(clip) / clip.w;
    return {(ndc.x * 0.5f + 0.5f) * float(width), (0.5f - ndc.y * 0.5f) * float(height), depth};
}

glm::vec3 Camera::rayDirection(float x, float y, int width, int height) const {
    const float aspect = float(width) / float(height);
    const float halfWidth = std::tan(glm::radians(fovX) * 0.5f);
    const float halfHeight = halfWidth / aspect;
    const float ndcX = x / float(width) * 2.0f - 1.0f;
    const float ndcY = 1.0f - y / float(height) * 2.0f;
    return glm::normalize(forward() + right() * (ndcX * halfWidth) + up() * (ndcY * halfHeight));
}

void Camera::turn(float yawDegrees, float pitchDegrees) {
    yaw = std::fmod(yaw + yawDegrees, 360.0f);
    pitch = std::clamp(pitch + pitchDegrees, -89.0f, 89.0f);
}

} // namespace q3view
