#include "q3light/lightgrid.h"

#include "q3light/progress.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace q3l {

GridDimensions gridDimensions(const glm::vec3& worldMins, const glm::vec3& worldMaxs, glm::vec3 gridSize) {
    GridDimensions d;
    d.size = gridSize;
    for (;;) {
        for (int a = 0; a < 3; ++a) {
            const float lo = std::ceil(worldMins[a] / d.size[a]);
            const float hi = std::floor(worldMaxs[a] / d.size[a]);
            d.origin[a] = d.size[a] * lo;
            d.counts[a] = std::max(int(hi - lo) + 1, 1);
        }
        if (d.total() <= kMaxGridPoints) return d;
        d.size *= 1.1f;
        d.grown = true;
    }
}

std::vector<GridCellLight> computeLightGrid(const DirectLighting& lighting, const GridDimensions& dims,
                                            DirectStats& stats) {
    std::vector<GridCellLight> cells(dims.total());
    const Scene& scene = lighting.scene();
    const int slices = dims.counts[2];
    std::vector<DirectStats> perSlice(static_cast<size_t>(slices));
    ProgressBar progress("light grid", size_t(slices));
    tbb::parallel_for(tbb::blocked_range<int>(0, slices, 1), [&](const tbb::blocked_range<int>& r) {
        for (int z = r.begin(); z != r.end(); ++z) {
            DirectStats& st = perSlice[size_t(z)];
            const glm::vec3 sliceMins =
                dims.origin + glm::vec3(0.0f, 0.0f, float(z) * dims.size.z) - glm::vec3(32.0f);
            const glm::vec3 sliceMaxs =
                dims.origin +
                glm::vec3(float(dims.counts[0] - 1) * dims.size.x, float(dims.counts[1] - 1) * dims.size.y,
                          float(z) * dims.size.z) +
                glm::vec3(32.0f);
            const LightCandidates all = lighting.candidates(sliceMins, sliceMaxs, {}, nullptr, 0.0f, st);
            // The cells of the slice that stand in open space (nudged out of brushes and out of the solid
            // structure or the void beyond the hull where one of them is close). A cell left there keeps
            // no light: the engine skips all-black cells when it interpolates, so they do not darken
            // the models beside a wall.
            auto closed = [&](const glm::vec3& p) {
                return scene.insideSolid(p) || scene.outsideClusters(p);
            };
            std::vector<glm::vec3> points;
            std::vector<size_t> cellOfPoint;
            for (int y = 0; y < dims.counts[1]; ++y)
                for (int x = 0; x < dims.counts[0]; ++x) {
                    glm::vec3 p = dims.origin + glm::vec3(float(x), float(y), float(z)) * dims.size;
                    if (closed(p)) {
                        static constexpr float kNudge[6][3] = {{0, 0, 8},  {0, 0, -8}, {8, 0, 0},
                                                               {-8, 0, 0}, {0, 8, 0},  {0, -8, 0}};
                        bool open = false;
                        for (const auto& n : kNudge) {
                            const glm::vec3 q = p + glm::vec3(n[0], n[1], n[2]) * 2.0f;
                            if (!closed(q)) {
                                p = q;
                                open = true;
                                break;
                            }
                        }
                        if (!open) continue;
                    }
                    points.push_back(p);
                    cellOfPoint.push_back((size_t(z) * dims.counts[1] + y) * dims.counts[0] + x);
                }
            // All the slice's cells at once, so that shadow rays to each light go out in packets; then
            // the arrivals grouped by cell.
            const std::vector<DirectLighting::LightArrival> arrivals =
                lighting.lightArrivals(points, all, st, /*nearField=*/false);
            std::vector<size_t> first(points.size() + 1, 0);
            for (const auto& a : arrivals)
                ++first[a.point + 1];
            for (size_t k = 0; k < points.size(); ++k)
                first[k + 1] += first[k];
            std::vector<size_t> order(arrivals.size());
            {
                std::vector<size_t> next(first.begin(), first.end() - 1);
                for (size_t i = 0; i < arrivals.size(); ++i)
                    order[next[arrivals[i].point]++] = i;
            }
            for (size_t k = 0; k < points.size(); ++k) {
                GridCellLight cell;
                glm::vec3 weighted(0.0f);
                for (size_t i = first[k]; i < first[k + 1]; ++i) {
                    const auto& c = arrivals[order[i]];
                    weighted += c.direction * (c.color.x + c.color.y + c.color.z);
                }
                if (glm::length(weighted) > 0.0f) cell.direction = glm::normalize(weighted);
                // q3map2's split, so that models keep their look: what the dominant direction does not
                // carry goes to the ambient at a quarter, and an eighth of the directed colour is added
                // to the ambient so that a model's far side is not black.
                for (size_t i = first[k]; i < first[k + 1]; ++i) {
                    const auto& c = arrivals[order[i]];
                    const float along = std::max(glm::dot(c.direction, cell.direction), 0.0f);
                    cell.directed += c.color * along;
                    cell.ambient += c.color * (1.0f - along) * kGridAmbientShare;
                }
                cell.ambient += cell.directed * kGridAmbientFromDirected;
                cells[cellOfPoint[k]] = cell;
            }
            progress.advance();
        }
    });
    for (const DirectStats& s : perSlice)
        stats.add(s);
    return cells;
}

std::array<uint8_t, 2> encodeGridDirection(const glm::vec3& direction) {
    constexpr float kTwoPi = 2.0f * glm::pi<float>();
    const glm::vec3 d = glm::normalize(direction);
    const float lng = std::acos(std::clamp(d.z, -1.0f, 1.0f));
    float lat = std::atan2(d.y, d.x);
    if (lat < 0.0f) lat += kTwoPi;
    const int lngByte = int(std::lround(lng * 256.0f / kTwoPi)) & 255;
    const int latByte = int(std::lround(lat * 256.0f / kTwoPi)) & 255;
    return {uint8_t(lngByte), uint8_t(latByte)};
}

glm::vec3 decodeGridDirection(const uint8_t latLong[2]) {
    constexpr float kStep = 2.0f * glm::pi<float>() / 256.0f;
    const float lng = float(latLong[0]) * kStep;
    const float lat = float(latLong[1]) * kStep;
    return {std::cos(lat) * std::sin(lng), std::sin(lat) * std::sin(lng), std::cos(lng)};
}

std::vector<bsp::GridPoint> encodeLightGrid(const std::vector<GridCellLight>& cells,
                                            const ColourPipeline& colour, const glm::vec3& ambient,
                                            const glm::vec3& minGridLight) {
    std::vector<bsp::GridPoint> out(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
        const GridCellLight& c = cells[i];
        glm::vec3 a = c.ambient + ambient;
        // _mingridlight: the total a model gets must not fall below it.
        const glm::vec3 total = a + c.directed;
        for (int k = 0; k < 3; ++k)
            if (total[k] < minGridLight[k]) a[k] += minGridLight[k] - total[k];
        const auto ab = colour.toBytes(a);
        const auto db = colour.toBytes(c.directed);
        const auto dir = encodeGridDirection(c.direction);
        bsp::GridPoint& g = out[i];
        std::copy(ab.begin(), ab.end(), g.ambient);
        std::copy(db.begin(), db.end(), g.directed);
        g.latLong[0] = dir[0];
        g.latLong[1] = dir[1];
    }
    return out;
}

} // namespace q3l
