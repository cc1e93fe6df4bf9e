#include "q3light/lightgrid.h"

#include "q3light/progress.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <span>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace q3l {

GridDimensions gridDimensions(const glm::vec3& worldMins, const glm::vec3& worldMaxs, glm::vec3 gridSize) {
    GridDimensions d;
    for (int a = 0; a < 3; ++a)
        d.size[a] = std::max(8.0f, std::floor(gridSize[a]));
    d.grown = d.size != gridSize;
    for (int axis = 0;; axis = (axis + 1) % 3) {
        for (int a = 0; a < 3; ++a) {
            const float lo = std::ceil(worldMins[a] / d.size[a]);
            const float hi = std::floor(worldMaxs[a] / d.size[a]);
            d.origin[a] = d.size[a] * lo;
            d.counts[a] = std::max(int(hi - lo) + 1, 1);
        }
        if (d.total() <= kMaxGridPoints) return d;
        d.size[axis] += 16.0f;
        d.grown = true;
    }
}

namespace {

// Point lights by exact position: a light standing on a cell's sample point.
using PositionKey = std::array<float, 3>;
std::map<PositionKey, std::vector<uint32_t>> pointLightsByPosition(const LightSet& lights) {
    std::map<PositionKey, std::vector<uint32_t>> out;
    for (uint32_t i = 0; i < lights.points.size(); ++i) {
        if (!lights.points[i].grid) continue; // nogrid
        const glm::vec3& o = lights.points[i].origin;
        out[{o.x, o.y, o.z}].push_back(i);
    }
    return out;
}

// The light of point lights standing exactly on `point`: q3map2 takes it at its 16-unit minimum distance,
// from no direction (the zero vector), so it all goes to the ambient part. Spotlights give nothing there.
glm::vec3 coincidentLight(const std::map<PositionKey, std::vector<uint32_t>>& byPosition,
                          const LightSet& lights, const glm::vec3& point) {
    const auto it = byPosition.find({point.x, point.y, point.z});
    if (it == byPosition.end()) return glm::vec3(0.0f);
    glm::vec3 sum(0.0f);
    for (uint32_t i : it->second) {
        const PointLight& light = lights.points[i];
        sum += light.color * DirectLighting::pointLightValue(light, point, 1.0f, 16.0f, nullptr);
    }
    return sum;
}

// q3map2's cheap grid: each point's arrivals in q3map2's order of its lights
// (DirectLighting::q3map2LightOrder), dropped once what came before has reached 255 in every channel.
void keepUntilWhite(std::vector<DirectLighting::LightArrival>& arrivals, size_t points) {
    std::stable_sort(arrivals.begin(), arrivals.end(), [](const auto& a, const auto& b) {
        return a.point != b.point ? a.point < b.point : a.q3map2Order < b.q3map2Order;
    });
    std::vector<glm::vec3> sum(points, glm::vec3(0.0f));
    std::erase_if(arrivals, [&](const DirectLighting::LightArrival& a) {
        glm::vec3& s = sum[a.point];
        if (s.x >= 255.0f && s.y >= 255.0f && s.z >= 255.0f) return true;
        s += a.color;
        return false;
    });
}

// Splits one cell's arrivals (first..last in `order`) into directed and ambient parts (lightgrid.h), plus
// `undirected` light that arrives from no direction. Arrivals from index `styledFrom` on are light styles'
// (of `styled`): they turn the direction only (q3map2 sums every light's direction, then keeps the steady
// light alone), but for the styles past the first three at the cell, which q3map2 adds to the steady light
// (its grid point has four style slots).
GridCellLight splitCell(const std::vector<DirectLighting::LightArrival>& arrivals, const size_t* order,
                        size_t count, const glm::vec3& undirected, const GridSettings& settings,
                        size_t styledFrom, const LightSet* styled) {
    std::vector<int> cellStyles; // ascending; the first three have slots of their own
    const auto styleOf = [&](const DirectLighting::LightArrival& a) {
        const uint32_t index = 0xffffffffu - uint32_t(a.q3map2Order & 0xffffffffu);
        return a.source == DirectLighting::Source::Area  ? styled->areas[index].style
               : a.source == DirectLighting::Source::Sun ? styled->suns[index].style
                                                         : styled->points[index].style;
    };
    if (styled)
        for (size_t i = 0; i < count; ++i)
            if (order[i] >= styledFrom) cellStyles.push_back(styleOf(arrivals[order[i]]));
    std::sort(cellStyles.begin(), cellStyles.end());
    cellStyles.erase(std::unique(cellStyles.begin(), cellStyles.end()), cellStyles.end());
    const auto steady = [&](size_t i) {
        if (order[i] < styledFrom) return true;
        const auto slot = std::lower_bound(cellStyles.begin(), cellStyles.end(), styleOf(arrivals[order[i]]));
        return slot - cellStyles.begin() >= 3;
    };
    GridCellLight cell;
    cell.open = true;
    glm::vec3 weighted(0.0f);
    for (size_t i = 0; i < count; ++i) {
        const auto& c = arrivals[order[i]];
        weighted += c.direction * glm::length(c.color);
    }
    const float length = glm::length(weighted);
    if (length > 0.0f) cell.direction = weighted / length;
    for (size_t i = 0; i < count; ++i) {
        if (!steady(i)) continue;
        const auto& c = arrivals[order[i]];
        float along = glm::dot(c.direction, cell.direction);
        // Along the dominant direction within float rounding: whole (a lone sun's 200 must not become 199).
        if (along > 0.999999f) along = 1.0f;
        const float w =
            std::max(0.0f, settings.ambientDirectionality +
                               along * (settings.directionality - settings.ambientDirectionality));
        cell.directed += c.color * w;
        cell.ambient += c.color * (1.0f - w) * kGridAmbientShare;
    }
    const float w = std::max(0.0f, settings.ambientDirectionality);
    cell.directed += undirected * w;
    cell.ambient += undirected * (1.0f - w) * kGridAmbientShare;
    return cell;
}

} // namespace

namespace {

// What lights the grid, built once; lightSlice lights one z slice of cells.
class GridLighter {
  public:
    GridLighter(const DirectLighting& lighting, const DirectLighting* styled, const GridDimensions& dims,
                const GridSettings& settings)
        : lighting_(lighting), styled_(styled), dims_(dims), settings_(settings),
          space_(*lighting.scene().bsp), lightsByPosition_(pointLightsByPosition(lighting.lights())),
          inhibitRadius_(0.5f * std::max({dims.size.x, dims.size.y, dims.size.z})) {}
    GridLighter(const GridLighter&) = delete;
    GridLighter& operator=(const GridLighter&) = delete;

    void lightSlice(int z, std::vector<GridCellLight>& cells, DirectStats& stats) const {
        // The cells of the slice where a model could stand (SampleSpace). Closed cells stay black: the
        // engine skips all-black cells when it interpolates, so they do not darken the models beside a wall.
        std::vector<glm::vec3> points;
        std::vector<size_t> cellOfPoint;
        for (int y = 0; y < dims_.counts[1]; ++y)
            for (int x = 0; x < dims_.counts[0]; ++x) {
                const size_t index = (size_t(z) * dims_.counts[1] + y) * dims_.counts[0] + x;
                const glm::vec3 corner = dims_.origin + glm::vec3(float(x), float(y), float(z)) * dims_.size;
                glm::vec3 p;
                if (!space_.samplePoint(index, corner, dims_.size, p)) continue;
                points.push_back(p);
                cellOfPoint.push_back(index);
            }
        // In chunks of points, so that what arrives at them (a few hundred lights a cell on a sky-lit map)
        // is held for a few rows at a time, not the whole slice.
        const LightCandidates candidates = sliceCandidates(lighting_, z, stats);
        const LightCandidates styledCandidates =
            styled_ ? sliceCandidates(*styled_, z, stats) : LightCandidates{};
        // The chunks in parallel too: a slice's share of the work varies, and slices alone leave one
        // thread with the last of them. Each chunk lights its own cells, so the order does not matter.
        const size_t chunks = (points.size() + kPointsPerChunk - 1) / kPointsPerChunk;
        std::vector<DirectStats> perChunk(chunks);
        tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
            const size_t begin = c * kPointsPerChunk;
            const size_t end = std::min(points.size(), begin + kPointsPerChunk);
            lightChunk(std::span<const glm::vec3>(points.data() + begin, end - begin),
                       std::span<const size_t>(cellOfPoint.data() + begin, end - begin), candidates,
                       styledCandidates, cells, perChunk[c]);
        });
        for (const DirectStats& s : perChunk)
            stats.add(s);
    }

  private:
    // One chunk of a slice's points (cells cellOfPoint).
    void lightChunk(std::span<const glm::vec3> chunk, std::span<const size_t> cellOfPoint,
                    const LightCandidates& candidates, const LightCandidates& styledCandidates,
                    std::vector<GridCellLight>& cells, DirectStats& stats) const {
        // Shadow rays start half a cell out, where the way there is open: one test of the ball for all
        // of a point's rays where no solid leaf is that near (most cells), else one per ray.
        // Elsewhere each ray's walk starts where the ball's parts.
        std::vector<uint8_t> ballOpen(chunk.size());
        std::vector<int> ballRoot(chunk.size(), 0);
        for (size_t k = 0; k < chunk.size(); ++k) {
            ballRoot[k] = space_.ballRoot(chunk[k], inhibitRadius_);
            ballOpen[k] = space_.ballOpen(chunk[k], inhibitRadius_, ballRoot[k]) ? 1 : 0;
        }
        const DirectLighting::ShadowStart start{
            inhibitRadius_, [&](size_t k, const glm::vec3& from, const glm::vec3& to) {
                return ballOpen[k] != 0 || space_.segmentOpen(from, to, ballRoot[k]);
            }};
        std::vector<DirectLighting::LightArrival> arrivals =
            arrivalsAt(lighting_, chunk, candidates, start, stats, settings_.cheap);
        // Floodlight: a directed part along +z among the arrivals, an ambient part beside them.
        std::vector<glm::vec3> floodAmbient;
        if (settings_.floodlight) {
            floodAmbient.resize(chunk.size());
            for (size_t k = 0; k < chunk.size(); ++k) {
                const GridFloodlight f =
                    gridFloodlight(lighting_.tracer(), space_, chunk[k], *settings_.floodlight);
                arrivals.push_back({k, glm::vec3(0.0f, 0.0f, 1.0f), f.directed, DirectLighting::Source::Sun});
                floodAmbient[k] = f.ambient;
            }
        }
        const size_t styledFrom = arrivals.size();
        if (styled_) {
            const auto styled = arrivalsAt(*styled_, chunk, styledCandidates, start, stats, false);
            arrivals.insert(arrivals.end(), styled.begin(), styled.end());
        }
        // The arrivals grouped by point of the chunk.
        std::vector<size_t> first(chunk.size() + 1, 0);
        for (const auto& a : arrivals)
            ++first[a.point + 1];
        for (size_t k = 0; k < chunk.size(); ++k)
            first[k + 1] += first[k];
        std::vector<size_t> order(arrivals.size());
        {
            std::vector<size_t> next(first.begin(), first.end() - 1);
            for (size_t i = 0; i < arrivals.size(); ++i)
                order[next[arrivals[i].point]++] = i;
        }
        for (size_t k = 0; k < chunk.size(); ++k) {
            GridCellLight& cell = cells[cellOfPoint[k]];
            cell = splitCell(arrivals, order.data() + first[k], first[k + 1] - first[k],
                             coincidentLight(lightsByPosition_, lighting_.lights(), chunk[k]), settings_,
                             styledFrom, styled_ ? &styled_->lights() : nullptr);
            if (!floodAmbient.empty()) cell.ambient += floodAmbient[k];
        }
    }

    // Cells lit at once: enough for full packets of shadow rays toward each light.
    static constexpr size_t kPointsPerChunk = 256;

    // The lights that may reach slice z (its cells' points stay within half a cell of their corners).
    LightCandidates sliceCandidates(const DirectLighting& lighting, int z, DirectStats& stats) const {
        const glm::vec3 sliceMins =
            dims_.origin + glm::vec3(0.0f, 0.0f, float(z) * dims_.size.z) - dims_.size * 0.5f;
        const glm::vec3 sliceMaxs =
            dims_.origin +
            glm::vec3(float(dims_.counts[0] - 1) * dims_.size.x, float(dims_.counts[1] - 1) * dims_.size.y,
                      float(z) * dims_.size.z) +
            dims_.size * 0.5f;
        LightCandidates candidates = lighting.candidates(sliceMins, sliceMaxs, {}, nullptr, 0.0f, stats);
        // q3map2's grid pass culls the lights without its grid flag (an entity's spawnflags 16, nogrid).
        std::erase_if(candidates.points,
                      [&](uint32_t index) { return !lighting.lights().points[index].grid; });
        return candidates;
    }

    // What arrives at `points` from `candidates`, all at once, so that shadow rays to each light go out in
    // packets (area lights as q3map2's grid takes them: the form factor facing each piece's origin;
    // -fast's cut-off on them is the light set's); then q3map2's cut-off for light entities
    // (GridSettings), on what arrives (a light's colour has a largest channel of 1, so that channel is its
    // value).
    std::vector<DirectLighting::LightArrival> arrivalsAt(const DirectLighting& lighting,
                                                         std::span<const glm::vec3> points,
                                                         const LightCandidates& candidates,
                                                         const DirectLighting::ShadowStart& start,
                                                         DirectStats& stats, bool cheap) const {
        std::vector<DirectLighting::LightArrival> arrivals =
            lighting.lightArrivals(points, candidates, stats, &start, settings_.falloffTolerance);
        // Area lights' contributions go too with `fast` (-fastgrid without -fast; -fast's own cut-off has
        // dropped them before their shadow rays).
        std::erase_if(arrivals, [&](const DirectLighting::LightArrival& a) {
            const bool cut = a.source == DirectLighting::Source::Point ||
                             (settings_.fast && a.source == DirectLighting::Source::Area);
            return cut && std::max({a.color.x, a.color.y, a.color.z}) <= settings_.falloffTolerance;
        });
        if (cheap) keepUntilWhite(arrivals, points.size());
        return arrivals;
    }

    const DirectLighting& lighting_;
    const DirectLighting* styled_; // the light styles' lights: the direction only (splitCell)
    const GridDimensions& dims_;
    const GridSettings& settings_;
    const SampleSpace space_;
    const std::map<PositionKey, std::vector<uint32_t>> lightsByPosition_;
    const float inhibitRadius_; // q3map2's grid traces ignore occluders this near, map units
};

} // namespace

std::vector<GridCellLight> computeLightGrid(const DirectLighting& lighting, const GridDimensions& dims,
                                            DirectStats& stats, const GridSettings& settings,
                                            const DirectLighting* styled) {
    std::vector<GridCellLight> cells(dims.total());
    const GridLighter lighter(lighting, styled, dims, settings);
    const int slices = dims.counts[2];
    std::vector<DirectStats> perSlice(static_cast<size_t>(slices));
    ProgressBar progress("light grid", size_t(slices));
    tbb::parallel_for(tbb::blocked_range<int>(0, slices, 1), [&](const tbb::blocked_range<int>& r) {
        for (int z = r.begin(); z != r.end(); ++z) {
            lighter.lightSlice(z, cells, perSlice[size_t(z)]);
            progress.advance();
        }
    });
    for (const DirectStats& s : perSlice)
        stats.add(s);
    return cells;
}

std::array<uint8_t, 2> encodeGridDirection(const glm::vec3& direction) {
    if (direction.x == 0.0f && direction.y == 0.0f) return {uint8_t(direction.z > 0.0f ? 0 : 128), 0};
    const glm::dvec3 d = glm::normalize(glm::dvec3(direction));
    constexpr double kBytesPerDegree = 255.0 / 360.0;
    constexpr double kDegrees = 180.0 / glm::pi<double>();
    // Truncated toward zero, then wrapped: a small negative azimuth gives 0, a larger one 255 and below.
    const int azimuth = int(std::atan2(d.y, d.x) * kDegrees * kBytesPerDegree);
    const int polar = int(std::acos(std::clamp(d.z, -1.0, 1.0)) * kDegrees * kBytesPerDegree);
    return {uint8_t(polar & 255), uint8_t(azimuth & 255)};
}

glm::vec3 decodeGridDirection(const uint8_t latLong[2]) {
    constexpr float kStep = 2.0f * glm::pi<float>() / 256.0f;
    const float lng = float(latLong[0]) * kStep;
    const float lat = float(latLong[1]) * kStep;
    return {std::cos(lat) * std::sin(lng), std::sin(lat) * std::sin(lng), std::cos(lng)};
}

std::vector<bsp::GridPoint> encodeLightGrid(const std::vector<GridCellLight>& cells,
                                            const ColourPipeline& colour, const glm::vec3& ambient,
                                            const glm::vec3& minGridLight, const GridSettings& settings) {
    std::vector<bsp::GridPoint> out(cells.size(), bsp::GridPoint{});
    for (size_t i = 0; i < cells.size(); ++i) {
        const GridCellLight& c = cells[i];
        if (!c.open) continue;
        const glm::vec3 a = glm::max(c.ambient + ambient, minGridLight);
        auto ab = colour.toBytes(a, settings.scale * settings.ambientScale);
        const auto db = colour.toBytes(c.directed, settings.scale);
        if (ab[0] + ab[1] + ab[2] == 0 && db[0] + db[1] + db[2] != 0) ab = {1, 1, 1};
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
