#include "q3light/trace_embree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <embree3/rtcore.h>
#include <glm/geometric.hpp>
#include <tbb/enumerable_thread_specific.h>

namespace q3l {

namespace {

constexpr unsigned kOpaqueGeometry = 0;
constexpr unsigned kSkyGeometry = 1;

// What a filter callback needs about the filtering surfaces.
struct FilterData {
    const OccluderMesh* mesh = nullptr;
    const Scene* scene = nullptr;
};

// Embree passes our context pointer through to the filter callback: the transmission of each ray
// accumulates here, indexed by the ray's id (its lane in a packet, 0 for a single ray).
struct TransmissionContext {
    RTCIntersectContext base;
    glm::vec3 transmission[RayTracer::kPacketSize];
};

void filterOccluded(const RTCFilterFunctionNArguments* args) {
    const auto* data = static_cast<const FilterData*>(args->geometryUserPtr);
    auto* context = reinterpret_cast<TransmissionContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
        const float u = RTCHitN_u(args->hit, args->N, i);
        const float v = RTCHitN_v(args->hit, args->N, i);
        const OccluderMesh& mesh = *data->mesh;
        const int surface = mesh.triangleSurface[prim];
        const int textureIndex = data->scene->filterTextureOfSurface[size_t(surface)];
        const SurfaceMaterial& material = data->scene->materials[size_t(surface)];
        glm::vec3 pass(1.0f);
        if (textureIndex >= 0) {
            const FilterTexture& tex = data->scene->filterTextures[size_t(textureIndex)];
            const glm::vec2 st =
                (1.0f - u - v) * mesh.st[3 * prim] + u * mesh.st[3 * prim + 1] + v * mesh.st[3 * prim + 2];
            auto wrap = [](float x, int n) {
                const int k = int(std::floor(x * float(n)));
                return ((k % n) + n) % n;
            };
            const uint8_t* texel = &tex.rgba[(size_t(wrap(st.y, tex.height)) * size_t(tex.width) +
                                              size_t(wrap(st.x, tex.width))) *
                                             4];
            if (material.lightFilter) pass *= glm::vec3(texel[0], texel[1], texel[2]) / 255.0f;
            if (material.alphaShadow) pass *= 1.0f - float(texel[3]) / 255.0f;
        }
        glm::vec3& transmission =
            context->transmission[RTCRayN_id(args->ray, args->N, i) % RayTracer::kPacketSize];
        transmission *= pass;
        // Keep going (reject the hit) unless almost nothing passes.
        if (std::max({transmission.x, transmission.y, transmission.z}) > 1.0f / 512.0f)
            args->valid[i] = 0;
        else
            transmission = glm::vec3(0.0f);
    }
}

RTCGeometry makeTriangles(RTCDevice device, const OccluderMesh& mesh) {
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                                 RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                                 std::max<size_t>(mesh.positions.size(), 1)));
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        vertices[3 * i] = mesh.positions[i].x;
        vertices[3 * i + 1] = mesh.positions[i].y;
        vertices[3 * i + 2] = mesh.positions[i].z;
    }
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangleCount()));
    std::copy(mesh.indices.begin(), mesh.indices.end(), indices);
    return geometry;
}

RTCRay makeRay(const glm::vec3& origin, const glm::vec3& dir, float distance) {
    RTCRay ray{};
    ray.org_x = origin.x;
    ray.org_y = origin.y;
    ray.org_z = origin.z;
    ray.dir_x = dir.x;
    ray.dir_y = dir.y;
    ray.dir_z = dir.z;
    ray.tnear = RayTracer::startOffset(origin);
    ray.tfar = distance;
    ray.mask = 0xFFFFFFFFu;
    ray.time = 0.0f;
    ray.flags = 0;
    ray.id = 0;
    return ray;
}

TransmissionContext makeTransmissionContext() {
    TransmissionContext context;
    rtcInitIntersectContext(&context.base);
    for (glm::vec3& t : context.transmission)
        t = glm::vec3(1.0f);
    return context;
}

// Lane i of a 16-wide packet.
void setLane(RTCRay16& packet, int i, const ShadowRay& ray) {
    packet.org_x[i] = ray.origin.x;
    packet.org_y[i] = ray.origin.y;
    packet.org_z[i] = ray.origin.z;
    packet.dir_x[i] = ray.dir.x;
    packet.dir_y[i] = ray.dir.y;
    packet.dir_z[i] = ray.dir.z;
    packet.tnear[i] = RayTracer::startOffset(ray.origin);
    packet.tfar[i] = ray.distance;
    packet.mask[i] = 0xFFFFFFFFu;
    packet.time[i] = 0.0f;
    packet.flags[i] = 0;
    packet.id[i] = unsigned(i);
}

// The packet's open lanes (valid[i] set) through the filtering surfaces: out[i] becomes the colour
// that passes, 0 where they block. Lanes past `count` repeat lane 0, masked off.
void filterLanes(RTCScene filtering, const ShadowRay* rays, int count, int* valid, glm::vec3* out) {
    TransmissionContext filter = makeTransmissionContext();
    RTCRay16 packet;
    for (int i = 0; i < RayTracer::kPacketSize; ++i)
        setLane(packet, i, rays[i < count ? i : 0]);
    rtcOccluded16(valid, filtering, &filter.base, &packet);
    for (int i = 0; i < count; ++i)
        if (valid[i] != 0) out[i] = packet.tfar[i] < 0.0f ? glm::vec3(0.0f) : filter.transmission[i];
}

} // namespace

struct RayTracer::Impl {
    const Scene* scene = nullptr;
    RTCDevice device = nullptr;
    RTCScene blockers = nullptr;   // opaque (geometry 0) and sky (geometry 1)
    RTCScene opaqueOnly = nullptr; // the same geometries, one per scene, for sky rays (see skyTransmission)
    RTCScene skyOnly = nullptr;
    RTCScene filtering = nullptr; // filtering surfaces; nullptr when there are none
    FilterData filterData;
    bool hasOpaque = false, hasSky = false;
    // Per opaque triangle: a face of a sky brush (a ray that meets it has reached the sky, as one that
    // meets the drawn sky surface in its plane; it blocks only the sky test, skyTransmission).
    std::vector<uint8_t> skyBrushFace;
    mutable tbb::enumerable_thread_specific<uint64_t> rays{0};

    ~Impl() {
        if (blockers) rtcReleaseScene(blockers);
        if (opaqueOnly) rtcReleaseScene(opaqueOnly);
        if (skyOnly) rtcReleaseScene(skyOnly);
        if (filtering) rtcReleaseScene(filtering);
        if (device) rtcReleaseDevice(device);
    }
};

RayTracer::RayTracer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
    Impl& s = *impl_;
    s.scene = &scene;
    s.device = rtcNewDevice(nullptr);
    if (!s.device) throw std::runtime_error("q3light: Embree device creation failed");
    s.blockers = rtcNewScene(s.device);
    rtcSetSceneFlags(s.blockers, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(s.blockers, RTC_BUILD_QUALITY_HIGH);
    // Attach in a fixed order so that geometry IDs are 0 (opaque) and 1 (sky) even when one is empty.
    s.opaqueOnly = rtcNewScene(s.device);
    s.skyOnly = rtcNewScene(s.device);
    for (RTCScene one : {s.opaqueOnly, s.skyOnly}) {
        rtcSetSceneFlags(one, RTC_SCENE_FLAG_ROBUST);
        rtcSetSceneBuildQuality(one, RTC_BUILD_QUALITY_HIGH);
    }
    for (const OccluderMesh* mesh : {&scene.opaque, &scene.sky}) {
        RTCGeometry g = makeTriangles(s.device, *mesh);
        if (mesh->triangleCount() == 0) rtcDisableGeometry(g);
        rtcCommitGeometry(g);
        rtcAttachGeometry(s.blockers, g);
        rtcAttachGeometry(mesh == &scene.opaque ? s.opaqueOnly : s.skyOnly, g);
        rtcReleaseGeometry(g);
    }
    s.hasOpaque = scene.opaque.triangleCount() > 0;
    s.hasSky = scene.sky.triangleCount() > 0;
    s.skyBrushFace.assign(scene.opaque.triangleCount(), 0);
    for (size_t t = 0; t < scene.opaque.triangleCount(); ++t) {
        const int32_t shader = t < scene.opaque.triangleShader.size() ? scene.opaque.triangleShader[t] : -1;
        s.skyBrushFace[t] = t < scene.opaque.triangleSurface.size() && scene.opaque.triangleSurface[t] < 0 &&
                            scene.bsp && shader >= 0 && size_t(shader) < scene.bsp->shaders.size() &&
                            (scene.bsp->shaders[size_t(shader)].surfaceFlags & flags::SurfSky);
    }
    rtcCommitScene(s.blockers);
    rtcCommitScene(s.opaqueOnly);
    rtcCommitScene(s.skyOnly);

    if (scene.filtered.triangleCount() > 0) {
        s.filtering = rtcNewScene(s.device);
        rtcSetSceneFlags(s.filtering, RTC_SCENE_FLAG_ROBUST);
        RTCGeometry g = makeTriangles(s.device, scene.filtered);
        s.filterData = {&scene.filtered, &scene};
        rtcSetGeometryUserData(g, &s.filterData);
        rtcSetGeometryOccludedFilterFunction(g, filterOccluded);
        rtcCommitGeometry(g);
        rtcAttachGeometry(s.filtering, g);
        rtcReleaseGeometry(g);
        rtcCommitScene(s.filtering);
    }
}

RayTracer::~RayTracer() = default;

glm::vec3 RayTracer::transmission(const glm::vec3& origin, const glm::vec3& dir, float distance) const {
    const Impl& s = *impl_;
    ++s.rays.local();
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray = makeRay(origin, dir, distance);
    rtcOccluded1(s.blockers, &context, &ray);
    if (ray.tfar < 0.0f) return glm::vec3(0.0f);
    if (!s.filtering) return glm::vec3(1.0f);
    TransmissionContext filter = makeTransmissionContext();
    RTCRay filterRay = makeRay(origin, dir, distance);
    rtcOccluded1(s.filtering, &filter.base, &filterRay);
    return filterRay.tfar < 0.0f ? glm::vec3(0.0f) : filter.transmission[0];
}

void RayTracer::transmission(const ShadowRay* rays, int count, glm::vec3* out) const {
    static_assert(kPacketSize == 16, "packets are RTCRay16");
    const Impl& s = *impl_;
    count = std::clamp(count, 0, kPacketSize);
    s.rays.local() += uint64_t(count);
    RTCRay16 packet;
    alignas(64) int valid[kPacketSize]; // Embree wants the mask aligned like the packet
    for (int i = 0; i < kPacketSize; ++i) {
        setLane(packet, i, rays[i < count ? i : 0]);
        valid[i] = i < count ? -1 : 0;
    }
    // Packet and single-ray traversal agree except on degenerate rays: axis-parallel rays that graze the
    // T-junction cracks between BSP faces, where either may call the crack open. On oacmpdm8 that is 7 of
    // 15 M shadow rays; with RTC_INTERSECT_CONTEXT_FLAG_COHERENT it is 27, for a few per cent of speed,
    // so the default (incoherent) traversal is kept.
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcOccluded16(valid, s.blockers, &context, &packet);
    bool anyOpen = false;
    for (int i = 0; i < count; ++i) {
        const bool blocked = packet.tfar[i] < 0.0f;
        out[i] = glm::vec3(blocked ? 0.0f : 1.0f);
        valid[i] = blocked || !s.filtering ? 0 : -1;
        anyOpen = anyOpen || valid[i] != 0;
    }
    if (anyOpen) filterLanes(s.filtering, rays, count, valid, out);
}

bool RayTracer::clearBetween(const glm::vec3& a, const glm::vec3& b) const {
    // Between, not at the ends: a face through `b` (a sample on the plane of a wall it touches) does not
    // count, as the tracer's start offset leaves out one through `a`.
    const float distance = glm::length(b - a);
    const float reach = distance - startOffset(b);
    return reach <= startOffset(a) || !intersect(a, (b - a) / distance, reach).hit;
}

RayHit RayTracer::intersect(const glm::vec3& origin, const glm::vec3& dir, float distance) const {
    const Impl& s = *impl_;
    ++s.rays.local();
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rayHit{};
    rayHit.ray = makeRay(origin, dir, distance);
    rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rayHit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s.blockers, &context, &rayHit);
    RayHit out;
    if (rayHit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
    out.hit = true;
    out.t = rayHit.ray.tfar;
    const bool skyMesh = rayHit.hit.geomID == kSkyGeometry;
    out.sky = skyMesh || s.skyBrushFace[rayHit.hit.primID];
    const OccluderMesh& mesh = skyMesh ? s.scene->sky : s.scene->opaque;
    out.surface = mesh.triangleSurface[rayHit.hit.primID];
    out.primitive = rayHit.hit.primID;
    glm::vec3 n(rayHit.hit.Ng_x, rayHit.hit.Ng_y, rayHit.hit.Ng_z);
    const float len = glm::length(n);
    n = len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
    out.normal = glm::dot(n, dir) > 0.0f ? -n : n;
    (void)kOpaqueGeometry;
    return out;
}

glm::vec3 RayTracer::skyTransmission(const glm::vec3& origin, const glm::vec3& dir) const {
    // One lane of the packet form, so that a ray alone and in a packet meet the same rule.
    const ShadowRay ray{origin, dir, kBeyondMapDistance};
    glm::vec3 out;
    skyTransmission(&ray, 1, &out);
    return out;
}

void RayTracer::skyTransmission(const ShadowRay* rays, int count, glm::vec3* out, int32_t skyShader) const {
    const Impl& s = *impl_;
    count = std::clamp(count, 0, kPacketSize);
    s.rays.local() += uint64_t(count);
    alignas(64) int valid[kPacketSize];
    for (int i = 0; i < kPacketSize; ++i)
        valid[i] = i < count ? -1 : 0;
    // The nearest sky surface along each ray first (a few hundred triangles: cheap), then whether anything
    // opaque lies before it: an occlusion query, which stops at the first blocker it meets.
    RTCRayHit16 toSky;
    for (int i = 0; i < kPacketSize; ++i) {
        setLane(toSky.ray, i,
                {rays[i < count ? i : 0].origin, rays[i < count ? i : 0].dir, kBeyondMapDistance});
        toSky.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        toSky.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    if (s.hasSky) rtcIntersect16(valid, s.skyOnly, &context, &toSky);
    // A map with sky surfaces is sealed: a ray that meets none has left through a leak or a gap. Without
    // any sky (a test scene), a ray that meets nothing is open.
    ShadowRay segment[kPacketSize];
    for (int i = 0; i < kPacketSize; ++i) {
        const bool reachesSky = toSky.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
        if (i < count && s.hasSky && !reachesSky) valid[i] = 0;
        if (i < count && reachesSky && skyShader >= 0 &&
            s.scene->sky.triangleShader[toSky.hit.primID[i]] != skyShader)
            valid[i] = 0;
        const ShadowRay& r = rays[i < count ? i : 0];
        // Up to the sky surface, less a start offset: the face of its sky brush lies in the same plane.
        const float toSurface =
            reachesSky ? toSky.ray.tfar[i] - startOffset(r.origin + r.dir * toSky.ray.tfar[i]) : 0.0f;
        segment[i] = {r.origin, r.dir, reachesSky ? std::max(toSurface, 0.0f) : kBeyondMapDistance};
        out[i < count ? i : 0] = glm::vec3(0.0f);
    }
    // The same rays (origins, directions, start offsets: lane by lane from the first packet), up to the sky.
    RTCRay16 packet = toSky.ray;
    for (int i = 0; i < kPacketSize; ++i) {
        packet.tfar[i] = segment[i].distance;
        packet.flags[i] = 0;
    }
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    if (s.hasOpaque) rtcOccluded16(valid, s.opaqueOnly, &context, &packet);
    bool anyOpen = false;
    for (int i = 0; i < count; ++i) {
        const bool open = valid[i] != 0 && packet.tfar[i] >= 0.0f;
        out[i] = glm::vec3(open ? 1.0f : 0.0f);
        valid[i] = open && s.filtering ? -1 : 0;
        anyOpen = anyOpen || valid[i] != 0;
    }
    // Through the filters up to the sky surface (or out of the map).
    if (anyOpen) filterLanes(s.filtering, segment, count, valid, out);
}

uint64_t RayTracer::raysTraced() const {
    uint64_t total = 0;
    for (uint64_t n : impl_->rays)
        total += n;
    return total;
}

} // namespace q3l
