#include "q3light/diff/diff_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "bsp/error.h"
#include "bsp/image.h"
#include "q3light/diff/surface_mesh.h"

namespace q3l::diff {

namespace {

constexpr std::array<uint8_t, 3> kUncoveredLuxel = {64, 64, 64};   // page luxel no surface point maps to
constexpr std::array<uint8_t, 3> kMapBackground = {224, 224, 224}; // top-down: nothing there
constexpr std::array<uint8_t, 3> kMismatchColour = {255, 0, 255};  // top-down: lightmapped in one file only
constexpr int kPageDisplayScale = 3;
constexpr int kWorstShownSize =
    192; // pixels the worst surfaces' crops are shown at, at least, on their long side
constexpr int32_t kSurfaceFlagSky =
    0x4; // SURF_SKY                                // pages are written 1:1, shown ×3

// Heat ramp anchors: magnitude as a multiple of the threshold, and its colour.
struct HeatStop {
    float ofThreshold;
    std::array<uint8_t, 3> colour;
};
constexpr HeatStop kHeatStops[] = {
    {0.0f, {16, 16, 16}},   {0.5f, {40, 70, 200}}, {1.0f, {40, 190, 90}},
    {2.0f, {250, 220, 40}}, {4.0f, {235, 40, 30}},
};

struct RgbImage {
    int width = 0, height = 0;
    std::vector<uint8_t> pixels; // RGB, rows top to bottom

    RgbImage(int w, int h, std::array<uint8_t, 3> fill)
        : width(w), height(h), pixels(size_t(w) * size_t(h) * 3) {
        for (size_t i = 0; i < pixels.size(); i += 3)
            std::copy(fill.begin(), fill.end(), pixels.begin() + long(i));
    }
    void set(int x, int y, std::array<uint8_t, 3> colour) {
        std::copy(colour.begin(), colour.end(),
                  pixels.begin() + long((size_t(y) * size_t(width) + size_t(x)) * 3));
    }
    void write(const std::string& path) const { bsp::writeImage(path, width, height, 3, pixels); }
};

// Largest per-channel difference magnitude at a surface point.
class PointDifference {
  public:
    PointDifference(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, int surface, SurfaceLighting lighting) {
        if (lighting == SurfaceLighting::Lightmap) {
            oldSampler_.emplace(oldBsp, surface);
            newSampler_.emplace(newBsp, surface);
        }
    }
    float operator()(const MeshVertex& point) const {
        const glm::vec3 oldColour = oldSampler_ ? oldSampler_->sample(point.oldLightmap) : point.oldColour;
        const glm::vec3 newColour = newSampler_ ? newSampler_->sample(point.newLightmap) : point.newColour;
        const glm::vec3 magnitude = glm::abs(newColour - oldColour);
        return std::max({magnitude.x, magnitude.y, magnitude.z});
    }
    const LightmapSampler* newSampler() const { return newSampler_ ? &*newSampler_ : nullptr; }

  private:
    std::optional<LightmapSampler> oldSampler_;
    std::optional<LightmapSampler> newSampler_;
};

// Clamps in floating point before converting, so far-away coordinates cannot overflow an int.
int pixelIndex(float coordinate, int low, int high) {
    if (!(coordinate >= float(low))) return low;
    return coordinate >= float(high) ? high : int(coordinate);
}

float cross2(glm::vec2 a, glm::vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Visits the pixel centres (x + 0.5, y + 0.5) inside the triangle abc (pixel coordinates) within the box
// [0, width) × [0, height), with the barycentric weights s (of b) and t (of c).
template <typename Visit>
void rasterizeTriangle(glm::vec2 a, glm::vec2 b, glm::vec2 c, int minX, int minY, int maxX, int maxY,
                       Visit&& visit) {
    const float area = cross2(b - a, c - a);
    if (!(std::abs(area) > 1e-6f)) return; // degenerate, or not finite
    const float lowX = std::min({a.x, b.x, c.x}), highX = std::max({a.x, b.x, c.x});
    const float lowY = std::min({a.y, b.y, c.y}), highY = std::max({a.y, b.y, c.y});
    const int x0 = pixelIndex(std::floor(lowX - 0.5f), minX, maxX);
    const int x1 = pixelIndex(std::ceil(highX - 0.5f), minX, maxX);
    const int y0 = pixelIndex(std::floor(lowY - 0.5f), minY, maxY);
    const int y1 = pixelIndex(std::ceil(highY - 0.5f), minY, maxY);
    constexpr float kEdgeSlack = 1e-4f; // centres on a shared edge belong to both triangles
    for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
            const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
            const float s = cross2(p - a, c - a) / area;
            const float t = cross2(b - a, p - a) / area;
            if (s >= -kEdgeSlack && t >= -kEdgeSlack && s + t <= 1.0f + kEdgeSlack) visit(x, y, s, t);
        }
    }
}

// Per-luxel heat of the new layout: the largest difference seen at each luxel centre, -1 where no
// surface point maps to it.
using PageHeat = std::vector<float>;

// Rasterises a lightmapped surface's triangles in the new file's texel space and records the difference at
// every luxel centre they cover (inside the surface's rectangle).
void addSurfaceHeat(const SurfaceMesh& mesh, const PointDifference& difference, PageHeat& heat) {
    const LuxelRect& rect = difference.newSampler()->rect();
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
        const MeshVertex& a = mesh.vertices[mesh.indices[i]];
        const MeshVertex& b = mesh.vertices[mesh.indices[i + 1]];
        const MeshVertex& c = mesh.vertices[mesh.indices[i + 2]];
        const float size = float(bsp::kLightmapSize);
        rasterizeTriangle(a.newLightmap * size, b.newLightmap * size, c.newLightmap * size, rect.x, rect.y,
                          rect.x + rect.width - 1, rect.y + rect.height - 1,
                          [&](int x, int y, float s, float t) {
                              float& luxel = heat[size_t(y) * bsp::kLightmapSize + size_t(x)];
                              luxel = std::max(luxel, difference(interpolate(a, b, c, s, t)));
                          });
    }
}

RgbImage pageImage(const bsp::Bsp& bsp, int page) {
    RgbImage image(bsp::kLightmapSize, bsp::kLightmapSize, {0, 0, 0});
    const uint8_t* bytes = bsp.lightmaps.data() + size_t(page) * bsp::kLightmapBytes;
    std::copy(bytes, bytes + bsp::kLightmapBytes, image.pixels.begin());
    return image;
}

RgbImage heatImage(const PageHeat& heat, const LuxelRect& rect, int scale, double threshold) {
    RgbImage image(rect.width * scale, rect.height * scale, {0, 0, 0});
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const float value =
                heat[size_t(rect.y + y / scale) * bsp::kLightmapSize + size_t(rect.x + x / scale)];
            image.set(x, y, value < 0 ? kUncoveredLuxel : heatColour(value, threshold));
        }
    }
    return image;
}

RgbImage cropImage(const bsp::Bsp& bsp, const LuxelRect& rect, int scale) {
    RgbImage image(rect.width * scale, rect.height * scale, {0, 0, 0});
    const uint8_t* page = bsp.lightmaps.data() + size_t(rect.page) * bsp::kLightmapBytes;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const uint8_t* texel =
                page + (size_t(rect.y + y / scale) * bsp::kLightmapSize + size_t(rect.x + x / scale)) * 3;
            image.set(x, y, {texel[0], texel[1], texel[2]});
        }
    }
    return image;
}

// Top-down (XY) view, north up: a floor plan (horizontal surfaces shaded by the height of the highest one,
// walls as light lines) under the largest difference of any surface point over each pixel.
class TopDownMap {
  public:
    TopDownMap(glm::vec3 low, glm::vec3 high, int longSide) : low_(low), high_(high) {
        const glm::vec2 extent = glm::max(glm::vec2(high - low), glm::vec2(1.0f));
        unitsPerPixel_ = std::max(extent.x, extent.y) / float(longSide);
        width_ = std::clamp(int(std::ceil(extent.x / unitsPerPixel_)), 1, longSide);
        height_ = std::clamp(int(std::ceil(extent.y / unitsPerPixel_)), 1, longSide);
        const size_t pixels = size_t(width_) * size_t(height_);
        heat_.assign(pixels, -1.0f);
        elevation_.assign(pixels, std::numeric_limits<float>::lowest());
        wall_.assign(pixels, 0);
        mismatch_.assign(pixels, 0);
    }

    // Horizontal-ish triangles by rasterising; walls, edge-on from above, by their sample points.
    void addSurface(const SurfaceMesh& mesh, const PointDifference& difference, float samplesPerLuxel) {
        forEachTriangle(mesh, [&](const MeshVertex& a, const MeshVertex& b, const MeshVertex& c) {
            const bool horizontal = isHorizontal(a, b, c);
            rasterize(a, b, c, [&](size_t pixel, const MeshVertex& point) {
                record(pixel, difference(point));
                if (horizontal) elevation_[pixel] = std::max(elevation_[pixel], point.position.z);
            });
            if (horizontal) return;
            forEachTriangleSamplePoint(a, b, c, samplesPerLuxel, [&](const MeshVertex& point) {
                const size_t pixel = pixelOf(point.position);
                record(pixel, difference(point));
                wall_[pixel] = 1;
            });
        });
        for (const MeshVertex& vertex : mesh.vertices)
            record(pixelOf(vertex.position), difference(vertex));
    }

    void addMismatch(const SurfaceMesh& mesh) {
        forEachTriangle(mesh, [&](const MeshVertex& a, const MeshVertex& b, const MeshVertex& c) {
            rasterize(a, b, c, [&](size_t pixel, const MeshVertex&) { mismatch_[pixel] = 1; });
        });
        for (const MeshVertex& vertex : mesh.vertices)
            mismatch_[pixelOf(vertex.position)] = 1;
    }

    RgbImage image(double threshold) const {
        RgbImage result(width_, height_, kMapBackground);
        const float heightRange = std::max(high_.z - low_.z, 1.0f);
        for (int y = 0; y < height_; ++y) {
            for (int x = 0; x < width_; ++x) {
                const size_t i = size_t(y) * size_t(width_) + size_t(x);
                if (mismatch_[i]) {
                    result.set(x, y, kMismatchColour);
                } else if (heat_[i] >= kShownDifference) {
                    result.set(x, y, heatColour(heat_[i], threshold));
                } else if (wall_[i]) {
                    result.set(x, y, kWallColour);
                } else if (elevation_[i] > std::numeric_limits<float>::lowest()) {
                    const float level = std::clamp((elevation_[i] - low_.z) / heightRange, 0.0f, 1.0f);
                    const auto grey =
                        uint8_t(std::lround(kFloorGreyLow + (kFloorGreyHigh - kFloorGreyLow) * level));
                    result.set(x, y, {grey, grey, grey});
                } else if (heat_[i] >= 0) {
                    result.set(x, y, kWallColour); // steep surfaces seen only through their vertices
                }
            }
        }
        return result;
    }
    float unitsPerPixel() const { return unitsPerPixel_; }

  private:
    static constexpr float kShownDifference = 0.5f; // 0..255 units; below it the floor plan shows through
    static constexpr std::array<uint8_t, 3> kWallColour = {185, 185, 185};
    static constexpr float kFloorGreyLow = 55.0f, kFloorGreyHigh = 140.0f;

    static bool isHorizontal(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c) {
        const glm::vec3 normal = glm::cross(b.position - a.position, c.position - a.position);
        const float length = glm::length(normal);
        return length > 0 && std::abs(normal.z) > 0.5f * length;
    }
    template <typename Visit> static void forEachTriangle(const SurfaceMesh& mesh, Visit&& visit) {
        for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
            visit(mesh.vertices[mesh.indices[i]], mesh.vertices[mesh.indices[i + 1]],
                  mesh.vertices[mesh.indices[i + 2]]);
    }
    glm::vec2 toPixel(glm::vec3 position) const {
        return {(position.x - low_.x) / unitsPerPixel_, (high_.y - position.y) / unitsPerPixel_};
    }
    size_t pixelOf(glm::vec3 position) const {
        const glm::vec2 pixel = toPixel(position);
        return size_t(pixelIndex(std::floor(pixel.y), 0, height_ - 1)) * size_t(width_) +
               size_t(pixelIndex(std::floor(pixel.x), 0, width_ - 1));
    }
    template <typename Visit>
    void rasterize(const MeshVertex& a, const MeshVertex& b, const MeshVertex& c, Visit&& visit) {
        rasterizeTriangle(toPixel(a.position), toPixel(b.position), toPixel(c.position), 0, 0, width_ - 1,
                          height_ - 1, [&](int x, int y, float s, float t) {
                              visit(size_t(y) * size_t(width_) + size_t(x), interpolate(a, b, c, s, t));
                          });
    }
    void record(size_t pixel, float value) { heat_[pixel] = std::max(heat_[pixel], value); }

    glm::vec3 low_, high_;
    float unitsPerPixel_ = 1.0f;
    int width_ = 1, height_ = 1;
    std::vector<float> heat_;      // largest difference, -1: no surface
    std::vector<float> elevation_; // highest horizontal surface, map units
    std::vector<uint8_t> wall_;
    std::vector<uint8_t> mismatch_;
};

std::string escapeHtml(const std::string& text) {
    std::string escaped;
    for (char c : text) {
        switch (c) {
        case '&':
            escaped += "&amp;";
            break;
        case '<':
            escaped += "&lt;";
            break;
        case '>':
            escaped += "&gt;";
            break;
        case '"':
            escaped += "&quot;";
            break;
        default:
            escaped += c;
        }
    }
    return escaped;
}

std::string number(double value, const char* format = "%.3f") {
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char text[48];
    std::snprintf(text, sizeof text, format, value);
    return text;
}

std::string figureCells(const DiffFigures& figures) {
    return "<td>" + std::to_string(figures.samples) + "</td><td>" + number(figures.mean, "%+.3f") +
           "</td><td>" + number(figures.rmse) + "</td><td>" + number(figures.psnr, "%.2f") + "</td><td>" +
           number(figures.maxAbs, "%.2f") + "</td><td>" + number(figures.p99, "%.2f") + "</td><td>" +
           number(100.0 * figures.shareOver, "%.2f") + "%</td>";
}

const char* kFigureHeader = "<th>samples</th><th>mean (new&minus;old)</th><th>RMSE</th><th>PSNR dB</th>"
                            "<th>max |&Delta;|</th><th>p99 |&Delta;|</th><th>share &gt; threshold</th>";

std::string imageTag(const std::string& file, int width, int height, const std::string& alt) {
    return "<img src=\"" + file + "\" width=\"" + std::to_string(width) + "\" height=\"" +
           std::to_string(height) + "\" alt=\"" + escapeHtml(alt) + "\">";
}

std::string pageFileName(const char* kind, int page) {
    char name[48];
    std::snprintf(name, sizeof name, "page_%03d_%s.png", page, kind);
    return name;
}

std::string worstFileName(size_t rank, const char* kind) {
    char name[48];
    std::snprintf(name, sizeof name, "worst_%02zu_%s.png", rank, kind);
    return name;
}

std::string legendHtml(double threshold) {
    std::string stops;
    const float full = kHeatStops[std::size(kHeatStops) - 1].ofThreshold;
    for (const HeatStop& stop : kHeatStops) {
        char text[64];
        std::snprintf(text, sizeof text, ", rgb(%d,%d,%d) %.1f%%", stop.colour[0], stop.colour[1],
                      stop.colour[2], double(100.0f * stop.ofThreshold / full));
        stops += text;
    }
    return "<div class=\"legend\"><span>0</span><div class=\"ramp\" style=\"background:linear-gradient(to "
           "right" +
           stops + ")\"></div><span>" + number(threshold * full, "%.0f") +
           " units and more</span></div><p class=\"note\">Heat maps show the largest colour-channel "
           "difference "
           "|new&minus;old| at each point (0..255 units; the threshold " +
           number(threshold, "%.1f") + " is green). Grey luxels: no surface point maps there.</p>\n";
}

void writeText(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw bsp::FormatError(path, "cannot write");
}

} // namespace

std::array<uint8_t, 3> heatColour(float magnitude, double threshold) {
    const float scaled = threshold > 0 ? magnitude / float(threshold) : (magnitude > 0 ? 1e9f : 0.0f);
    if (!(scaled > kHeatStops[0].ofThreshold)) return kHeatStops[0].colour;
    for (size_t i = 1; i < std::size(kHeatStops); ++i) {
        const HeatStop& low = kHeatStops[i - 1];
        const HeatStop& high = kHeatStops[i];
        if (scaled <= high.ofThreshold) {
            const float f = (scaled - low.ofThreshold) / (high.ofThreshold - low.ofThreshold);
            std::array<uint8_t, 3> colour{};
            for (int c = 0; c < 3; ++c)
                colour[size_t(c)] = uint8_t(std::lround(float(low.colour[size_t(c)]) * (1.0f - f) +
                                                        float(high.colour[size_t(c)]) * f));
            return colour;
        }
    }
    return kHeatStops[std::size(kHeatStops) - 1].colour;
}

namespace {

// Creates the report folder; throws unless `report` is the comparison of these two files.
void prepareReportFolder(const std::string& directory, const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp,
                         const DiffReport& report) {
    std::error_code error;
    std::filesystem::create_directories(directory, error);
    if (error || !std::filesystem::is_directory(directory))
        throw bsp::FormatError(directory, "cannot create the report folder" +
                                              (error ? " (" + error.message() + ")" : std::string()));
    // A report from other files would index past these files' surfaces and pages.
    const bool sameFiles =
        report.oldPages == oldBsp.numLightmaps() && report.newPages == newBsp.numLightmaps() &&
        oldBsp.surfaces.size() == newBsp.surfaces.size() &&
        std::all_of(report.surfaces.begin(), report.surfaces.end(), [&](const SurfaceDiff& s) {
            return s.surface >= 0 && size_t(s.surface) < oldBsp.surfaces.size();
        });
    if (!sameFiles)
        throw bsp::FormatError(directory, "the comparison given does not belong to these two maps");
}

// Meshes of every compared surface (in report.surfaces' order) and of every mismatched one, and their
// bounds (map units; zero when there is no vertex).
struct ReportMeshes {
    std::vector<SurfaceMesh> compared, mismatched;
    glm::vec3 low{std::numeric_limits<float>::max()}, high{std::numeric_limits<float>::lowest()};
};

ReportMeshes reportMeshes(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, const DiffReport& report) {
    ReportMeshes out;
    out.compared.reserve(report.surfaces.size());
    const auto grow = [&](const SurfaceMesh& mesh) {
        for (const MeshVertex& vertex : mesh.vertices) {
            out.low = glm::min(out.low, vertex.position);
            out.high = glm::max(out.high, vertex.position);
        }
    };
    for (const SurfaceDiff& surface : report.surfaces) {
        out.compared.push_back(buildSurfaceMesh(oldBsp, newBsp, surface.surface));
        grow(out.compared.back());
    }
    for (const LightingMismatch& mismatch : report.mismatches) {
        out.mismatched.push_back(buildSurfaceMesh(oldBsp, newBsp, mismatch.surface));
        grow(out.mismatched.back());
    }
    if (out.low.x > out.high.x) out.low = out.high = glm::vec3(0.0f);
    return out;
}

// Heat in the new layout per page (-1: no sample), and the differences drawn into the top-down map.
std::vector<PageHeat> drawHeat(const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp, const DiffReport& report,
                               const ReportMeshes& meshes, float samplesPerLuxel, TopDownMap& map) {
    std::vector<PageHeat> pageHeat(size_t(report.newPages),
                                   PageHeat(size_t(bsp::kLightmapSize) * bsp::kLightmapSize, -1.0f));
    for (size_t i = 0; i < report.surfaces.size(); ++i) {
        const SurfaceDiff& surface = report.surfaces[i];
        const PointDifference difference(oldBsp, newBsp, surface.surface, surface.lighting);
        if (surface.lighting == SurfaceLighting::Lightmap)
            addSurfaceHeat(meshes.compared[i], difference, pageHeat[size_t(surface.newLightmapNum)]);
        // Sky faces would hide the floor plan under one flat roof, and are never lit.
        const int shader = oldBsp.surfaces[size_t(surface.surface)].shaderNum;
        if ((oldBsp.shaders[size_t(shader)].surfaceFlags & kSurfaceFlagSky) == 0)
            map.addSurface(meshes.compared[i], difference, samplesPerLuxel);
    }
    for (const SurfaceMesh& mesh : meshes.mismatched)
        map.addMismatch(mesh);
    return pageHeat;
}

// The page's head, the verdict and the violations.
void htmlHead(std::ostringstream& html, const HtmlReportOptions& options, double threshold) {
    html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>q3light diff: "
         << escapeHtml(options.oldPath) << " vs " << escapeHtml(options.newPath) << "</title>\n<style>\n"
         << "body{font-family:sans-serif;background:#202124;color:#ddd;margin:1.5em}\n"
         << "table{border-collapse:collapse;margin:0.5em 0}\n"
         << "th,td{border:1px solid #555;padding:2px 8px;text-align:right}\n"
         << "th:first-child,td.text{text-align:left}\n"
         << "img{image-rendering:pixelated;margin:2px;vertical-align:top;border:1px solid #444}\n"
         << ".legend{display:flex;align-items:center;gap:0.5em}\n"
         << ".ramp{width:320px;height:14px;border:1px solid #555}\n"
         << ".pass{color:#6c6}.fail{color:#e66}.note{color:#aaa;font-size:90%}\n"
         << "figure{display:inline-block;margin:4px}figcaption{font-size:80%;color:#aaa}\n"
         << "</style>\n</head>\n<body>\n";
    html << "<h1>Lighting difference</h1>\n<p>Old: " << escapeHtml(options.oldPath)
         << "<br>\nNew: " << escapeHtml(options.newPath) << "<br>\nThreshold: " << number(threshold, "%.2f")
         << " units</p>\n";
    if (options.violations.empty()) {
        html << "<p class=\"pass\">PASS: within the limits.</p>\n";
    } else {
        html << "<p class=\"fail\">FAIL:</p>\n<ul>\n";
        for (const std::string& line : options.violations)
            html << "<li>" << escapeHtml(line) << "</li>\n";
        html << "</ul>\n";
    }
}

// The summary table and the legend.
void htmlSummary(std::ostringstream& html, const DiffReport& report, double threshold) {
    html << "<h2>Summary</h2>\n<table>\n<tr><th>figure</th>" << kFigureHeader << "</tr>\n";
    html << "<tr><td class=\"text\">lightmaps (on surfaces)</td>" << figureCells(report.lightmap)
         << "</tr>\n";
    html << "<tr><td class=\"text\">vertex colours</td>" << figureCells(report.vertex) << "</tr>\n";
    html << "<tr><td class=\"text\">grid ambient</td>" << figureCells(report.grid.ambient) << "</tr>\n";
    html << "<tr><td class=\"text\">grid directed</td>" << figureCells(report.grid.directed) << "</tr>\n";
    html << "</table>\n<p>Grid direction over " << report.grid.direction.cells << " cells lit in both: mean "
         << number(report.grid.direction.meanDegrees, "%.2f") << "&deg;, p99 "
         << number(report.grid.direction.p99Degrees, "%.2f") << "&deg;, max "
         << number(report.grid.direction.maxDegrees, "%.2f") << "&deg;. Grid cells: " << report.grid.oldCells
         << " old, " << report.grid.newCells << " new, " << report.grid.cellsCompared << " compared.<br>\n"
         << "Lightmap pages: " << report.oldPages << " old, " << report.newPages
         << " new. Surfaces compared: " << report.surfaces.size() << ".</p>\n";
    html << legendHtml(threshold);
}

// The top-down map section (its image is written by the caller).
void htmlTopDown(std::ostringstream& html, const TopDownMap& map, const RgbImage& mapImage) {
    html << "<h2>Whole map, top-down</h2>\n<p class=\"note\">North up, "
         << number(map.unitsPerPixel(), "%.2f")
         << " map units a pixel. Differences of 0.5 units and more in the heat colours; under them a floor "
            "plan: horizontal surfaces in greys by height (lighter is higher), walls light grey; magenta: "
            "lightmapped in one file only.</p>\n"
         << imageTag("map_heat.png", mapImage.width, mapImage.height, "top-down heat map") << "\n";
}

// The worst surfaces by RMSE: figures, and for lightmapped ones crops of both files and the heat (written).
void htmlWorstSurfaces(std::ostringstream& html, const std::filesystem::path& folder, const bsp::Bsp& oldBsp,
                       const bsp::Bsp& newBsp, const DiffReport& report,
                       const std::vector<PageHeat>& pageHeat, const HtmlReportOptions& options) {
    const double threshold = report.threshold;
    html << "<h2>Worst surfaces by RMSE</h2>\n";
    if (report.worst.empty()) html << "<p>No surface differs.</p>\n";
    const size_t shown = std::min(report.worst.size(), size_t(std::max(options.worstSurfaces, 0)));
    const int scale = std::max(options.cropScale, 1);
    for (size_t rank = 0; rank < shown; ++rank) {
        const SurfaceDiff& surface = report.surfaces[report.worst[rank]];
        html << "<h3>#" << rank + 1 << ": surface " << surface.surface << ", " << escapeHtml(surface.shader)
             << " (" << lightingName(surface.lighting) << ")</h3>\n<p>Centroid ("
             << number(surface.centroid.x, "%.0f") << " " << number(surface.centroid.y, "%.0f") << " "
             << number(surface.centroid.z, "%.0f") << ")";
        if (surface.lighting == SurfaceLighting::Lightmap)
            html << ", page " << surface.oldLightmapNum << " old, " << surface.newLightmapNum << " new";
        html << "</p>\n<table>\n<tr>" << kFigureHeader << "</tr>\n<tr>" << figureCells(surface.figures)
             << "</tr>\n</table>\n";
        if (surface.lighting != SurfaceLighting::Lightmap) continue;
        const LuxelRect oldRect = luxelRect(oldBsp, surface.surface);
        const LuxelRect newRect = luxelRect(newBsp, surface.surface);
        const RgbImage oldCrop = cropImage(oldBsp, oldRect, scale);
        const RgbImage newCrop = cropImage(newBsp, newRect, scale);
        const RgbImage heat = heatImage(pageHeat[size_t(newRect.page)], newRect, scale, threshold);
        const std::pair<const RgbImage*, const char*> images[] = {
            {&oldCrop, "old"}, {&newCrop, "new"}, {&heat, "heat"}};
        // Small rectangles are shown larger still (the browser keeps the pixels sharp).
        const int longest =
            std::max(oldCrop.width, std::max(oldCrop.height, std::max(newCrop.width, newCrop.height)));
        const int shownScale = std::max(1, kWorstShownSize / std::max(longest, 1));
        for (const auto& [image, kind] : images) {
            const std::string file = worstFileName(rank, kind);
            image->write((folder / file).string());
            html << "<figure>"
                 << imageTag(file, image->width * shownScale, image->height * shownScale,
                             std::string(kind) + " lightmap")
                 << "<figcaption>" << kind << "</figcaption></figure>\n";
        }
    }
}

// Every lightmap page of both files and the heat map in the new layout (written).
void htmlPages(std::ostringstream& html, const std::filesystem::path& folder, const bsp::Bsp& oldBsp,
               const bsp::Bsp& newBsp, const DiffReport& report, const std::vector<PageHeat>& pageHeat) {
    const double threshold = report.threshold;
    html
        << "<h2>Lightmap pages</h2>\n<p class=\"note\">Each file's pages as stored; the heat map is drawn in "
           "the new file's layout.</p>\n";
    const int pages = std::max(report.oldPages, report.newPages);
    const int shownSize = bsp::kLightmapSize * kPageDisplayScale;
    const LuxelRect wholePage;
    for (int page = 0; page < pages; ++page) {
        html << "<h3>Page " << page << "</h3>\n";
        if (page < report.oldPages) {
            const std::string file = pageFileName("old", page);
            pageImage(oldBsp, page).write((folder / file).string());
            html << "<figure>" << imageTag(file, shownSize, shownSize, "old page")
                 << "<figcaption>old</figcaption></figure>\n";
        } else {
            html << "<p>Not in the old file.</p>\n";
        }
        if (page < report.newPages) {
            const std::string newFile = pageFileName("new", page);
            const std::string heatFile = pageFileName("heat", page);
            pageImage(newBsp, page).write((folder / newFile).string());
            heatImage(pageHeat[size_t(page)], wholePage, 1, threshold).write((folder / heatFile).string());
            html << "<figure>" << imageTag(newFile, shownSize, shownSize, "new page")
                 << "<figcaption>new</figcaption></figure>\n<figure>"
                 << imageTag(heatFile, shownSize, shownSize, "heat map")
                 << "<figcaption>heat</figcaption></figure>\n";
        } else {
            html << "<p>Not in the new file.</p>\n";
        }
    }
}

// The surfaces lightmapped in one file only.
void htmlMismatches(std::ostringstream& html, const DiffReport& report) {
    if (!report.mismatches.empty()) {
        html << "<h2>Lightmapped in one file only</h2>\n<table>\n<tr><th>surface</th><th>shader</th>"
                "<th>old lightmap</th><th>new lightmap</th><th>centroid</th></tr>\n";
        for (const LightingMismatch& mismatch : report.mismatches)
            html << "<tr><td>" << mismatch.surface << "</td><td class=\"text\">"
                 << escapeHtml(mismatch.shader) << "</td><td>" << mismatch.oldLightmapNum << "</td><td>"
                 << mismatch.newLightmapNum << "</td><td>" << number(mismatch.centroid.x, "%.0f") << " "
                 << number(mismatch.centroid.y, "%.0f") << " " << number(mismatch.centroid.z, "%.0f")
                 << "</td></tr>\n";
        html << "</table>\n";
    }
}

} // namespace

void writeHtmlReport(const std::string& directory, const bsp::Bsp& oldBsp, const bsp::Bsp& newBsp,
                     const DiffReport& report, const HtmlReportOptions& options) {
    prepareReportFolder(directory, oldBsp, newBsp, report);
    const std::filesystem::path folder(directory);
    const double threshold = report.threshold;
    const ReportMeshes meshes = reportMeshes(oldBsp, newBsp, report);
    TopDownMap map(meshes.low, meshes.high, std::max(options.mapLongSide, 1));
    const std::vector<PageHeat> pageHeat =
        drawHeat(oldBsp, newBsp, report, meshes, options.samplesPerLuxel, map);
    const RgbImage mapImage = map.image(threshold);
    mapImage.write((folder / "map_heat.png").string());

    std::ostringstream html;
    htmlHead(html, options, threshold);
    htmlSummary(html, report, threshold);
    htmlTopDown(html, map, mapImage);
    htmlWorstSurfaces(html, folder, oldBsp, newBsp, report, pageHeat, options);
    htmlPages(html, folder, oldBsp, newBsp, report, pageHeat);
    htmlMismatches(html, report);
    html << "</body>\n</html>\n";
    writeText((folder / "index.html").string(), html.str());
}

} // namespace q3l::diff
